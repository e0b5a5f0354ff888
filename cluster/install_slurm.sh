#!/usr/bin/env bash
# Install a single-host SLURM (Debian's slurm-wlm) with munge and accounting
# (slurmdbd backed by a local MariaDB).  Idempotent: packages that are already
# installed are left alone.  Needs root (or sudo) and the Debian mirrors.
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

PKGS=(slurm-wlm slurmdbd slurm-client munge mariadb-server mariadb-client)

missing=()
for p in "${PKGS[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if [ "${#missing[@]}" -eq 0 ]; then
    echo "install_slurm: all packages already installed (${PKGS[*]})"
else
    echo "install_slurm: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    # Keep the packages' postinst from starting daemons through a missing init
    # system (no systemd in a container): start_slurm.sh starts them itself.
    policy_created=0
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
        $SUDO chmod +x /usr/sbin/policy-rc.d
        policy_created=1
    fi
    $SUDO apt-get update
    $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
    if [ "$policy_created" -eq 1 ]; then $SUDO rm -f /usr/sbin/policy-rc.d; fi
fi

# munge needs a key; the Debian package normally creates one, make sure.
if [ ! -s /etc/munge/munge.key ]; then
    echo "install_slurm: creating /etc/munge/munge.key"
    if command -v mungekey >/dev/null 2>&1; then
        $SUDO mungekey --create --force
    else
        $SUDO dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
    fi
    $SUDO chown munge:munge /etc/munge/munge.key
    $SUDO chmod 400 /etc/munge/munge.key
fi

echo "install_slurm: slurm $(dpkg-query -W -f='${Version}' slurm-wlm), munge $(dpkg-query -W -f='${Version}' munge)"
