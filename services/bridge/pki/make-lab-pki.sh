#!/usr/bin/env bash
# Makes a lab's certificate authority and one certificate per host, for
# hint-bridge's mutual TLS. Keys are written into DIR (a run folder; never
# commit them) with mode 0600.
#
#   make-lab-pki.sh DIR HOST[=IP,IP...] [HOST[=IP,...]]...
#   make-lab-pki.sh /var/lib/hint/pki lab-a=192.168.0.10 lab-b=192.168.0.11
#
# Writes DIR/ca.pem (+ ca.key, which signs; keep it off the lab hosts after
# use) and, per host, DIR/HOST.pem and DIR/HOST.key. The host name is the
# certificate's common name, which deploy/bridge/zenoh.json5's access control
# lists; the IPs (and the name) go in its subjectAltName, which Zenoh checks
# against the address it connects to. Idempotent: an existing CA is reused,
# an existing host certificate kept. Needs openssl.
set -euo pipefail
log() { echo "make-lab-pki: $*" >&2; }
[ $# -ge 2 ] || { sed -n '2,15p' "$0" >&2; exit 2; }
command -v openssl >/dev/null || { log "openssl is required (tools/setup.d/80-bridge.sh)"; exit 1; }
dir=$1; shift
mkdir -p "$dir"
umask 077
days=825
if [ ! -s "$dir/ca.pem" ] || [ ! -s "$dir/ca.key" ]; then
  log "making the lab CA in $dir"
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
    -keyout "$dir/ca.key" -out "$dir/ca.pem" -days "$days" \
    -subj "/CN=HINT lab CA" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign" 2>/dev/null
fi
for spec in "$@"; do
  host=${spec%%=*}
  ips=""
  [ "$spec" != "$host" ] && ips=${spec#*=}
  [[ "$host" =~ ^[A-Za-z0-9._-]+$ ]] || { log "bad host name: $host"; exit 2; }
  if [ -s "$dir/$host.pem" ] && [ -s "$dir/$host.key" ]; then
    log "$host: kept"
    continue
  fi
  san="DNS:$host"
  IFS=',' read -ra list <<< "$ips"
  for ip in "${list[@]}"; do [ -n "$ip" ] && san="$san,IP:$ip"; done
  ext=$(mktemp)
  printf 'subjectAltName=%s\nbasicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth,clientAuth\n' "$san" > "$ext"
  openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
    -keyout "$dir/$host.key" -out "$dir/$host.csr" -subj "/CN=$host" 2>/dev/null
  openssl x509 -req -in "$dir/$host.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" \
    -CAcreateserial -out "$dir/$host.pem" -days "$days" -extfile "$ext" 2>/dev/null
  rm -f "$dir/$host.csr" "$ext"
  log "$host: certificate for $san"
done
