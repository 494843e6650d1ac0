#!/usr/bin/env bash
# deploy/pki.sh: the credentials of a DDS Security deployment (openssl).
#
#   deploy/pki.sh OUT [--bin DIR] [--days N] [--expired ROLE]
#
# Writes into OUT:
#   ca/ca.pem, ca/ca.key     one CA, which signs the identities and the
#                            governance and permissions documents
#   governance.xml           the domain rules (every gamatr domain 0..230):
#                            only authenticated participants join; discovery,
#                            liveliness and every topic's data and metadata
#                            are encrypted; read and write access controlled
#   <role>/                  a credentials directory per role (learner, sim,
#                            monitor), what `--secure DIR` takes:
#                            identity_ca.pem identity.pem identity.key
#                            permissions_ca.pem governance.p7s
#                            permissions.xml permissions.p7s
#
# Permissions (rules are read in order, the first that matches decides;
# subscribing comes first, so that every identity may create every topic):
# the learner may publish and subscribe every topic; sim and
# monitor may publish every topic but those that `gamatr-bus topics` marks
# as learner-only (weights, control), and subscribe every topic. --expired
# ROLE issues that role's certificate with a validity that has already
# ended (for tests). --days: validity of the certificates (default 365).
# --bin: directory of gamatr-bus (default: build/bin beside this script).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
out="" bin="$here/../build/bin" days=365 expired=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --days) days=$2; shift 2 ;;
    --expired) expired=$2; shift 2 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    -*) echo "pki.sh: unknown option $1" >&2; exit 2 ;;
    *) [[ -z $out ]] || { echo "pki.sh: one OUT directory" >&2; exit 2; }; out=$1; shift ;;
  esac
done
[[ -n $out ]] || { echo "usage: deploy/pki.sh OUT [--bin DIR] [--days N] [--expired ROLE]" >&2; exit 2; }
[[ $days =~ ^[1-9][0-9]*$ ]] || { echo "pki.sh: --days: a positive integer (got '$days')" >&2; exit 2; }
roles=(learner sim monitor)
if [[ -n $expired && ! " ${roles[*]} " == *" $expired "* ]]; then
  echo "pki.sh: --expired: one of ${roles[*]} (got '$expired')" >&2; exit 2
fi
command -v openssl > /dev/null || { echo "pki.sh: openssl not found" >&2; exit 1; }
[[ -x $bin/gamatr-bus ]] || { echo "pki.sh: $bin/gamatr-bus not found (--bin)" >&2; exit 1; }

# The learner-only topics, from the topic table.
mapfile -t learner_only < <("$bin/gamatr-bus" topics | awk '$4 == "learner" { print $1 }')
[[ ${#learner_only[@]} -gt 0 ]] || { echo "pki.sh: gamatr-bus topics lists no learner-only topic" >&2; exit 1; }

mkdir -p "$out/ca"
ca="$out/ca"
openssl req -x509 -newkey rsa:2048 -nodes -sha256 -days $((days + 1)) \
  -keyout "$ca/ca.key" -out "$ca/ca.pem" -subj "/O=gamatr/CN=gamatr CA" 2> /dev/null
chmod 600 "$ca/ca.key"

sign() {  # sign IN OUT: S/MIME signature by the CA, as DDS Security reads it
  openssl smime -sign -in "$1" -text -out "$2" -signer "$ca/ca.pem" -inkey "$ca/ca.key"
}

domains='<domains><id_range><min>0</min><max>230</max></id_range></domains>'
cat > "$out/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$out/governance.xml" "$out/governance.p7s"

# A CA database for `openssl ca`, which (unlike `x509 -req`) sets any
# start and end date: the way to an expired certificate.
db="$ca/db"; mkdir -p "$db"; : > "$db/index.txt"; echo 1000 > "$db/serial"
cat > "$db/ca.cnf" <<EOF
[ ca ]
default_ca = gamatr
[ gamatr ]
database = $db/index.txt
serial = $db/serial
new_certs_dir = $db
certificate = $ca/ca.pem
private_key = $ca/ca.key
default_md = sha256
policy = any
unique_subject = no
copy_extensions = none
[ any ]
organizationName = supplied
commonName = supplied
EOF

for role in "${roles[@]}"; do
  d="$out/$role"; mkdir -p "$d"
  subject="/O=gamatr/CN=gamatr-$role"
  openssl req -newkey rsa:2048 -nodes -sha256 -keyout "$d/identity.key" \
    -out "$d/identity.csr" -subj "$subject" 2> /dev/null
  chmod 600 "$d/identity.key"
  if [[ $role == "$expired" ]]; then
    dates=(-startdate 20200101000000Z -enddate 20200102000000Z)
    not_after="2020-01-02T00:00:00"
  else
    dates=(-days "$days")
    not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
  fi
  openssl ca -batch -notext -config "$db/ca.cnf" "${dates[@]}" \
    -in "$d/identity.csr" -out "$d/identity.pem" 2> /dev/null
  rm -f "$d/identity.csr"
  cp "$ca/ca.pem" "$d/identity_ca.pem"
  cp "$ca/ca.pem" "$d/permissions_ca.pem"
  cp "$out/governance.p7s" "$d/governance.p7s"
  deny=""
  if [[ $role != learner ]]; then
    topics=""
    for t in "${learner_only[@]}"; do topics+="<topic>*_$t</topic>"; done
    deny="<deny_rule>$domains<publish><topics>$topics</topics></publish></deny_rule>"
  fi
  cat > "$d/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="gamatr-$role">
      <subject_name>CN=gamatr-$role,O=gamatr</subject_name>
      <validity>
        <not_before>2020-01-01T00:00:00</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        $domains
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      $deny
      <allow_rule>
        $domains
        <publish><topics><topic>*</topic></topics></publish>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$d/permissions.xml" "$d/permissions.p7s"
done
echo "pki.sh: CA, governance and credentials of ${roles[*]} in $out${expired:+ ($expired expired)}"
