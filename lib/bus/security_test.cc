#include "bus/security.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "bus/bus.h"

namespace gamatr::bus {
namespace {

namespace fs = std::filesystem;

// A credentials directory of empty files (the checks read names, not
// contents; Cyclone parses them when a participant is created).
std::string MakeDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("gamatr-sec-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  for (const std::string& f : SecurityFiles()) std::ofstream(d / f) << "x";
  return d.string();
}

TEST(SecurityTest, DirectoryNeedsEveryFile) {
  const std::string d = MakeDir("files");
  EXPECT_TRUE(CheckSecurityDir(d).ok());
  fs::remove(d + "/identity.key");
  const Status s = CheckSecurityDir(d);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("secure: " + d + "/identity.key: missing", 0), 0u)
      << s.message();
  EXPECT_NE(CheckSecurityDir(d + "/nope").message().find("not a directory"),
            std::string::npos);
  EXPECT_FALSE(CheckSecurityDir("").ok());
  // BusOptions checks it once, with the rest of the options.
  BusOptions o;
  o.security_dir = d;
  EXPECT_EQ(o.Validate().message().rfind("secure: ", 0), 0u);
  fs::remove_all(d);
}

TEST(SecurityTest, QosNamesTheFilesAndThePlugins) {
  const std::string d = MakeDir("qos");
  dds_qos_t* q = dds_create_qos();
  ASSERT_TRUE(SetSecurityQos(d, q).ok());
  char* v = nullptr;
  ASSERT_TRUE(dds_qget_prop(q, "dds.sec.auth.identity_certificate", &v));
  EXPECT_EQ(std::string(v),
            "file:" + fs::absolute(d + "/identity.pem").string());
  dds_free(v);
  ASSERT_TRUE(dds_qget_prop(q, "dds.sec.access.permissions", &v));
  EXPECT_EQ(std::string(v),
            "file:" + fs::absolute(d + "/permissions.p7s").string());
  dds_free(v);
  for (const char* kind : {"auth", "access", "crypto"}) {
    const std::string key = std::string("dds.sec.") + kind + ".library.path";
    ASSERT_TRUE(dds_qget_prop(q, key.c_str(), &v)) << key;
    EXPECT_TRUE(fs::exists(v)) << key << " = " << v;
    dds_free(v);
  }
  dds_delete_qos(q);
  fs::remove_all(d);
}

}  // namespace
}  // namespace gamatr::bus
