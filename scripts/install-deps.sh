#!/usr/bin/env bash
# Installs the Debian packages the build and the tests need; skips what is present.
# Idempotent: a second run installs nothing and takes a second.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libbox2d-dev libembree-dev libeigen3-dev libnlopt-cxx-dev libsundials-dev
  libzstd-dev liblz4-dev libspng-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libcpp-httplib-dev libxxhash-dev libssl-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  # examples/python: bc_torch.py (PyTorch 1.13) and analyse_run.py (matplotlib); their tests fail without them.
  python3-torch python3-matplotlib
  nodejs npm
)
# Tests only: the report's headless render (and its fonts), the one-node
# Slurm cluster of tests/slurm (scripts/slurm-start.sh), and clang++ 14 for the
# runner that tests/clang builds (scripts/clang-ci.sh; ccache is used where
# installed, not installed here).
if [ "${1:-}" = "--tests" ]; then
  packages+=(chromium fonts-dejavu-core slurm-wlm munge clang-14)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    # nodejs/npm may come from elsewhere on the machine: accept a working binary.
    case "$p" in
      nodejs) command -v node >/dev/null 2>&1 && continue ;;
      npm) command -v npm >/dev/null 2>&1 && continue ;;
    esac
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get -o DPkg::Lock::Timeout=300 update -qq
$SUDO apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends "${missing[@]}"
