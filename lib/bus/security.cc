#include "bus/security.h"

#include <unistd.h>

#include <filesystem>

namespace gamatr::bus {

namespace {

std::string FileUri(const std::string& dir, const std::string& name) {
  return "file:" + std::filesystem::absolute(dir + "/" + name).string();
}

// Each file of a credentials directory and the DDS Security property that
// names it: the one table of both.
struct CredentialFile {
  const char* file;
  const char* property;
};
constexpr CredentialFile kCredentialFiles[] = {
    {"identity_ca.pem", "dds.sec.auth.identity_ca"},
    {"identity.pem", "dds.sec.auth.identity_certificate"},
    {"identity.key", "dds.sec.auth.private_key"},
    {"permissions_ca.pem", "dds.sec.access.permissions_ca"},
    {"governance.p7s", "dds.sec.access.governance"},
    {"permissions.p7s", "dds.sec.access.permissions"},
};

}  // namespace

const std::vector<std::string>& SecurityFiles() {
  static const std::vector<std::string> files = [] {
    std::vector<std::string> f;
    for (const CredentialFile& c : kCredentialFiles) f.push_back(c.file);
    return f;
  }();
  return files;
}

const char* SecurityPluginDir() { return GAMATR_DDS_SECURITY_PLUGIN_DIR; }

Status CheckSecurityDir(const std::string& dir) {
  if (dir.empty()) return Status::InvalidArgument("secure: empty directory");
  if (!std::filesystem::is_directory(dir))
    return Status::InvalidArgument("secure: '" + dir + "' is not a directory");
  for (const std::string& f : SecurityFiles()) {
    const std::string path = dir + "/" + f;
    if (access(path.c_str(), R_OK) != 0) {
      return Status::InvalidArgument("secure: " + path +
                                     ": missing or unreadable (deploy/pki.sh "
                                     "writes a credentials directory)");
    }
  }
  return Status::Ok();
}

Status SetSecurityQos(const std::string& dir, dds_qos_t* qos) {
  GAMATR_RETURN_IF_ERROR(CheckSecurityDir(dir));
  const std::string plugins = SecurityPluginDir();
  struct Plugin {
    const char* kind;  // auth, access, crypto
    const char* lib;
    const char* init;
    const char* fini;
  };
  const Plugin ps[] = {
      {"auth", "libdds_security_auth.so", "init_authentication",
       "finalize_authentication"},
      {"access", "libdds_security_ac.so", "init_access_control",
       "finalize_access_control"},
      {"crypto", "libdds_security_crypto.so", "init_crypto", "finalize_crypto"},
  };
  for (const Plugin& p : ps) {
    const std::string base = std::string("dds.sec.") + p.kind + ".library.";
    dds_qset_prop(qos, (base + "path").c_str(),
                  (plugins + "/" + p.lib).c_str());
    dds_qset_prop(qos, (base + "init").c_str(), p.init);
    dds_qset_prop(qos, (base + "finalize").c_str(), p.fini);
  }
  for (const CredentialFile& c : kCredentialFiles)
    dds_qset_prop(qos, c.property, FileUri(dir, c.file).c_str());
  return Status::Ok();
}

}  // namespace gamatr::bus
