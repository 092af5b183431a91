# Sourced by .ci/nostd-build.sh and tests/firmware/run.sh: Debian packages
# and Debian's cargo for the bare-metal builds (the rustup toolchain has no
# thumb targets).

# install_missing LABEL PACKAGE...: installs the packages that are not
# installed yet (one `apt-get update`, only then; sudo when not root).
install_missing() {
    local label=$1 pkg missing=() sudo=()
    shift
    for pkg in "$@"; do
        if [ "$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null)" != "install ok installed" ]; then
            missing+=("$pkg")
        fi
    done
    [ "${#missing[@]}" -gt 0 ] || return 0
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    echo "$label: installing ${missing[*]}"
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# dcargo DIR ARGS...: Debian's cargo and rustc in DIR, with no inherited
# flags, wrappers or target dir that would change the build.
dcargo() {
    local dir=$1
    shift
    (cd "$dir" && env \
        -u RUSTFLAGS -u CARGO_ENCODED_RUSTFLAGS -u CARGO_BUILD_RUSTFLAGS \
        -u RUSTC_WRAPPER -u CARGO_BUILD_RUSTC_WRAPPER -u CARGO_TARGET_DIR \
        -u CARGO_BUILD_TARGET -u RUSTUP_TOOLCHAIN \
        PATH=/usr/bin:/bin RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 \
        /usr/bin/cargo "$@")
}
