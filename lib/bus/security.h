// DDS Security for a participant: the authentication (PKI-DH), access
// control (signed governance and permissions) and cryptography (AES-GCM)
// plugins that ship with Cyclone DDS, configured from one directory of
// credentials per identity, as deploy/pki.sh writes them:
//
//   identity_ca.pem     the CA that signs every identity of the deployment
//   identity.pem        this participant's certificate (signed by that CA)
//   identity.key        its private key
//   permissions_ca.pem  the CA that signs governance and permissions
//   governance.p7s      the domain's rules (S/MIME signed)
//   permissions.p7s     what this identity may publish and subscribe
//
// Thread safety: pure functions.
#ifndef GAMATR_BUS_SECURITY_H_
#define GAMATR_BUS_SECURITY_H_

#include <dds/dds.h>

#include <string>
#include <vector>

#include "common/status.h"

namespace gamatr::bus {

// The files of a credentials directory, in the order above.
const std::vector<std::string>& SecurityFiles();

// Checks that `dir` holds every file of SecurityFiles(), readable; the
// error names the field ("secure") and the missing file.
Status CheckSecurityDir(const std::string& dir);

// Sets the dds.sec.* properties of a participant QoS for the credentials
// in `dir` (checked first) and the plugins of this Cyclone installation.
Status SetSecurityQos(const std::string& dir, dds_qos_t* qos);

// Where Cyclone's security plugins were found at build time.
const char* SecurityPluginDir();

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_SECURITY_H_
