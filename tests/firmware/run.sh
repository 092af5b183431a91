#!/usr/bin/env bash
# Runs wmido-core on Cortex-M4F and Cortex-M7 under QEMU and checks that its
# results are bit-identical to the host's (issue #9).
#
# The firmware (this folder) marches the 60 arm2d frames of src/frames.rs
# with WMIDO (k = 10, l = 5, activation dynamics on), or with
# `--features upper-limb` 15 frames of the default upper-limb model
# (src/frames_upper_limb.rs, k = 10, l = 5: the paper's window, whose
# workspace fits the 4 MiB of RAM), and prints an FNV-1a 64 hash of the
# bits of every saved frame's activations and reactions; the host test
# host/tests/firmware_bits.rs checks that both frame files are up to date
# and prints the same hashes of the same runs natively. ELFs:
#   generic  thumbv7em-none-eabihf as is (fpv4-sp-d16: every f64 operation
#            in soft float), run on mps2-an386 (Cortex-M4F) and on
#            mps2-an500 (Cortex-M7);
#   m7       -C target-cpu=cortex-m7 (fp-armv8-d16: f64 in hardware), run on
#            mps2-an500;
#   defmt    generic with `--features defmt` (the core's per-window defmt
#            log, DEFMT_LOG=debug, frames to semihosting through
#            defmt-semihosting; not decoded here), run on mps2-an386;
#   ul, ul-m7  generic and m7 with `--features upper-limb`, run on
#            mps2-an386 and mps2-an500;
#   ul-so, ul-so-m7  the same with `--features so`: SO (k = 1) over the
#            upper-limb frames, linked into 512 KiB of RAM (issue #18);
#   ul-so-warm-m7  m7 with `--features warm`: the same SO warm-started.
# QEMU runs with -icount shift=0 (one instruction = 1 ns of virtual time),
# so the SysTick count the firmware prints (core clock 25 MHz) gives the
# instruction count: clocks × 40.
#
# Installs missing Debian packages (one `apt-get update`, only then).
# Exits non-zero if a build or run fails, a window is not Solved, or a hash
# differs from the host's.
set -euo pipefail

target=thumbv7em-none-eabihf
packages=(rustc-web cargo-web rust-web-src lld-22 qemu-system-arm)
run_timeout=600 # s per QEMU run (a run takes ~10 s on a 2-core x86_64)

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"

trap 'rc=$?; [ "$rc" -eq 0 ] || echo "firmware: FAILED (exit $rc)" >&2' EXIT

# shellcheck source=../../.ci/debian-rust.sh
source "$root/.ci/debian-rust.sh"
install_missing firmware "${packages[@]}"
echo "firmware: $(/usr/bin/rustc --version), $(qemu-system-arm --version | head -n 1)"

# The host's hash (and the frames.rs freshness check) first: it needs no
# Debian toolchain, and a stale frames.rs fails here with its fix.
host_log="$(cd "$root" && cargo test -q -p wmido --test firmware_bits -- --nocapture 2>&1)" || {
    echo "$host_log" >&2
    echo "firmware: host test firmware_bits failed" >&2
    exit 1
}
host_hash() {
    local h
    h="$(sed -n "s/^host hash $1 \(0x[0-9a-f]\{16\}\)\$/\1/p" <<<"$host_log")"
    if [ -z "$h" ]; then
        echo "$host_log" >&2
        echo "firmware: no 'host hash $1' line from the host test" >&2
        exit 1
    fi
    echo "$h"
}
arm2d_hash="$(host_hash arm2d)"
ul_hash="$(host_hash upper-limb)"
ul_so_hash="$(host_hash upper-limb-so)"
ul_so_warm_hash="$(host_hash upper-limb-so-warm)"
echo "firmware: host (x86_64, std): arm2d hash $arm2d_hash, upper-limb hash $ul_hash, upper-limb SO hash $ul_so_hash (warm $ul_so_warm_hash)"

build=(build --release -Zbuild-std=core --target "$target")
dcargo "$here" "${build[@]}" --target-dir target
# Appended to the rustflags of .cargo/config.toml (config arrays are joined).
dcargo "$here" "${build[@]}" --target-dir target/m7 \
    --config "target.$target.rustflags=[\"-C\", \"target-cpu=cortex-m7\"]"
# The core's defmt feature with its per-window log compiled in (DEFMT_LOG).
DEFMT_LOG=debug dcargo "$here" "${build[@]}" --target-dir target/defmt --features defmt
dcargo "$here" "${build[@]}" --target-dir target/ul --features upper-limb
dcargo "$here" "${build[@]}" --target-dir target/ul-m7 --features upper-limb \
    --config "target.$target.rustflags=[\"-C\", \"target-cpu=cortex-m7\"]"
# SO over the upper-limb frames, linked into 512 KiB of RAM (issue #18)
dcargo "$here" "${build[@]}" --target-dir target/ul-so --features so
dcargo "$here" "${build[@]}" --target-dir target/ul-so-m7 --features so \
    --config "target.$target.rustflags=[\"-C\", \"target-cpu=cortex-m7\"]"
dcargo "$here" "${build[@]}" --target-dir target/ul-so-warm-m7 --features warm \
    --config "target.$target.rustflags=[\"-C\", \"target-cpu=cortex-m7\"]"
generic="$here/target/$target/release/wmido-firmware"
m7="$here/target/m7/$target/release/wmido-firmware"
with_defmt="$here/target/defmt/$target/release/wmido-firmware"
ul="$here/target/ul/$target/release/wmido-firmware"
ul_m7="$here/target/ul-m7/$target/release/wmido-firmware"
ul_so="$here/target/ul-so/$target/release/wmido-firmware"
ul_so_m7="$here/target/ul-so-m7/$target/release/wmido-firmware"
ul_so_warm_m7="$here/target/ul-so-warm-m7/$target/release/wmido-firmware"
if ! grep -aq '"wmido window {=usize}' "$with_defmt"; then
    echo "firmware: the defmt build has no per-window log string" >&2
    exit 1
fi

if command -v size >/dev/null; then
    for elf in "$generic" "$m7" "$with_defmt" "$ul" "$ul_m7" "$ul_so" "$ul_so_m7" "$ul_so_warm_m7"; do
        echo "firmware: size ${elf#"$here"/}: $(size "$elf" | awk 'NR == 2 { printf "text %d, data %d, bss %d bytes", $1, $2, $3 }')"
    done
fi

status=0
# run MACHINE CPU LABEL ELF HOST_HASH
run() {
    local machine=$1 cpu=$2 label=$3 elf=$4 host_hash=$5 log rc=0
    log="$(timeout "$run_timeout" qemu-system-arm -cpu "$cpu" -machine "$machine" \
        -nographic -monitor none -serial none -icount shift=0 \
        -semihosting-config enable=on,target=native -kernel "$elf" 2>&1 | tr -d '\000')" || rc=$?
    local hash windows clocks workspace stack
    hash="$(sed -n 's/^firmware hash \(0x[0-9a-f]\{16\}\)$/\1/p' <<<"$log")"
    # (binary defmt frames may precede a line: not anchored)
    windows="$(grep -ac 'window [0-9]* Solved ' <<<"$log" || true)"
    clocks="$(sed -n 's/^firmware: core clocks \([0-9]*\)$/\1/p' <<<"$log")"
    stack="$(sed -n 's/^firmware: stack below main \([0-9]*\) bytes$/\1/p' <<<"$log")"
    workspace="$(sed -n 's/.*; workspace \([0-9]* f64 = [0-9]* bytes\)$/\1/p' <<<"$log")"
    if [ "$rc" -ne 0 ] || [ -z "$hash" ]; then
        echo "$log" >&2
        echo "firmware: $machine ($label): FAILED (QEMU exit $rc)" >&2
        status=1
        return
    fi
    local verdict="matches host"
    if [ "$hash" != "$host_hash" ]; then
        verdict="DIFFERS from host $host_hash"
        status=1
    fi
    echo "firmware: $machine ($label): $windows windows solved, hash $hash, $verdict;" \
        "$((clocks * 40)) instructions (icount), workspace $workspace," \
        "stack below main $stack bytes"
}
run mps2-an386 cortex-m4 "arm2d, Cortex-M4F, soft f64" "$generic" "$arm2d_hash"
run mps2-an500 cortex-m7 "arm2d, Cortex-M7, soft f64" "$generic" "$arm2d_hash"
run mps2-an500 cortex-m7 "arm2d, Cortex-M7, target-cpu=cortex-m7, hardware f64" "$m7" "$arm2d_hash"
run mps2-an386 cortex-m4 "arm2d, Cortex-M4F, defmt log on" "$with_defmt" "$arm2d_hash"
run mps2-an386 cortex-m4 "upper-limb k = 10, Cortex-M4F, soft f64" "$ul" "$ul_hash"
run mps2-an500 cortex-m7 "upper-limb k = 10, Cortex-M7, target-cpu=cortex-m7, hardware f64" "$ul_m7" "$ul_hash"
run mps2-an386 cortex-m4 "upper-limb SO in 512 KiB, Cortex-M4F, soft f64" "$ul_so" "$ul_so_hash"
run mps2-an500 cortex-m7 "upper-limb SO in 512 KiB, Cortex-M7, target-cpu=cortex-m7, hardware f64" "$ul_so_m7" "$ul_so_hash"
run mps2-an500 cortex-m7 "upper-limb SO in 512 KiB, warm start, Cortex-M7, target-cpu=cortex-m7, hardware f64" "$ul_so_warm_m7" "$ul_so_warm_hash"
exit "$status"
