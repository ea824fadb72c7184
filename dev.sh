#!/usr/bin/env bash
# The two quick-start commands of the README:
#   ./dev.sh demo   render the embedded default scene on the GPU (lavapipe where there is
#                   none) to out/default.png, and write its vertices to out/default.json
#                   and its polylines to out/default.svg
#   ./dev.sh test   run every test: the Rust ones, then the Python package's (built from
#                   python/ by pip into target/python-venv, checked against scipy and
#                   geomdl from PyPI)
# Both first install what a fresh Debian 12 machine lacks: the Vulkan loader, Mesa's
# lavapipe driver and the Khronos validation layer (the GPU backend runs on them), a C/C++
# toolchain, numpy and scipy (independent implementations the tests compare against),
# the icons and fonts the SVG and glyph tests draw (adwaita-icon-theme, fonts-dejavu-core,
# fonts-cantarell for CFF outlines), and a Rust toolchain new enough for usvg (via
# rustup, if cargo is missing or older than 1.89).
set -euo pipefail
cd "$(dirname "$0")"

MIN_RUST_MINOR=89
DEBIAN_PACKAGES=(mesa-vulkan-drivers libvulkan1 vulkan-validationlayers vulkan-tools
                 build-essential pkg-config ca-certificates curl
                 python3-numpy python3-scipy python3-venv
                 adwaita-icon-theme fonts-dejavu-core fonts-cantarell)

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
        echo "dev.sh: need root (or sudo) to install: $*" >&2; exit 1
    fi
}

install_debian_packages() {
    command -v dpkg-query >/dev/null || return 0  # not Debian: assume the packages are there
    local missing=()
    for p in "${DEBIAN_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        echo "dev.sh: installing ${missing[*]}"
        as_root apt-get update -qq
        as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
    fi
}

rust_is_recent() {
    command -v cargo >/dev/null || return 1
    local minor
    minor=$(cargo --version | sed -E 's/^cargo 1\.([0-9]+).*/\1/')
    [ "${minor:-0}" -ge "$MIN_RUST_MINOR" ]
}

install_rust() {
    [ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
    rust_is_recent && return 0
    echo "dev.sh: installing a Rust toolchain with rustup"
    curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal --component clippy,rustfmt
    . "$HOME/.cargo/env"
}

# The Python package: pip builds it from python/ (maturin, release) into a virtual
# environment of its own, with the libraries its tests compare against.
test_python() {
    local venv=target/python-venv
    [ -x "$venv/bin/python" ] || "${PYTHON:-python3}" -m venv "$venv"
    local pip=("$venv/bin/pip" install -q --disable-pip-version-check)
    "${pip[@]}" "numpy>=1.21" "scipy>=1.10" "geomdl>=5.3" "pytest>=7"
    "${pip[@]}" ./python
    "$venv/bin/pytest" -q python/tests
    "$venv/bin/python" -c 'import doctest, sys, curvetess
sys.exit(doctest.testmod(curvetess, extraglobs={"curvetess": curvetess}).failed)'
}

install_debian_packages
install_rust

case "${1:-}" in
    demo)
        mkdir -p out
        cargo run --release --quiet -- render --default-scene --show-control -o out/default.png
        cargo run --release --quiet -- tessellate --default-scene --derivatives 2 -o out/default.json
        cargo run --release --quiet -- tessellate --default-scene -o out/default.svg
        echo "wrote out/default.png (the curves with their control polygons), out/default.json and out/default.svg"
        ;;
    test)
        cargo test
        test_python
        ;;
    *)
        echo "usage: ./dev.sh demo | test" >&2
        exit 2
        ;;
esac
