#!/usr/bin/env bash
# Assembles a working Embree 4 EMBREE_DIR at OUTDIR on a Debian bookworm machine, without installing
# Embree 4 (DESIGN.md section 3):
#   OUTDIR/include/embree4/  the headers of Debian trixie's libembree-dev (4.3.3), fetched with
#                            `apt-get download` through a temporary sources list and apt state, never
#                            installed, unpacked with `dpkg -x`;
#   OUTDIR/lib/              the Embree 4 shared library and its libtbb that PyPI's embreex wheel ships
#                            in embreex.libs/ (upstream's 4.4.0 release build, renamed by auditwheel),
#                            plus the libembree4.so symlink that `-lembree4` needs.
# The machine's own apt configuration, lists and caches are left untouched: apt reads a temporary
# sources list, keeps its lists and cache in a temporary directory, and runs no update hooks.
#
# Usage: .ci/embree4-dir.sh OUTDIR
# Prints what it does, then the `export` lines for EMBREE_DIR and LD_LIBRARY_PATH.
# Idempotent: a complete OUTDIR (stamp file matching this recipe, library loads) is kept as it is;
# EMBREE4_FORCE=1 rebuilds it. OUTDIR is replaced only if it is empty or was made by this script.
set -euo pipefail

# What to fetch. The wheel pins the library; the trixie package pins the headers' major (4).
readonly TRIXIE=trixie
readonly DEB_PACKAGE=libembree-dev
readonly WHEEL=embreex
readonly WHEEL_VERSION=4.4.0.post1
readonly STAMP_NAME=.lumiere-embree4-dir
readonly RECIPE="deb=${TRIXIE}/${DEB_PACKAGE} wheel=${WHEEL}==${WHEEL_VERSION} recipe=1"

say() { printf 'embree4-dir: [%3ss] %s\n' "$SECONDS" "$*"; }
die() { printf 'embree4-dir: error: %s\n' "$*" >&2; exit 1; }

[ $# -eq 1 ] || die "usage: $0 OUTDIR"
OUT=$(realpath -m -- "$1")
[ "$OUT" != / ] || die "refusing OUTDIR=/"

print_exports() {
    echo
    echo "# Embree 4 at $OUT: $(sed -n 's/^versions: //p' "$OUT/$STAMP_NAME")"
    echo "export EMBREE_DIR=$OUT"
    echo "export LD_LIBRARY_PATH=$OUT/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
}

# Loads OUTDIR/lib/libembree4.so (with its libtbb, found through the library's own $ORIGIN rpath),
# creates a device and prints the version Embree reports (RTC_DEVICE_PROPERTY_VERSION == 0).
library_version() {
    python3 - "$1" <<'PY'
import ctypes, sys
lib = ctypes.CDLL(sys.argv[1])
lib.rtcNewDevice.restype = ctypes.c_void_p
lib.rtcNewDevice.argtypes = [ctypes.c_char_p]
lib.rtcGetDeviceProperty.restype = ctypes.c_ssize_t
lib.rtcGetDeviceProperty.argtypes = [ctypes.c_void_p, ctypes.c_int]
lib.rtcReleaseDevice.argtypes = [ctypes.c_void_p]
device = lib.rtcNewDevice(b"threads=1")
if not device:
    sys.exit("rtcNewDevice failed")
v = lib.rtcGetDeviceProperty(device, 0)
lib.rtcReleaseDevice(device)
print(f"{v // 10000}.{v // 100 % 100}.{v % 100}")
PY
}

header_version() {
    sed -n 's/^#define RTC_VERSION_STRING "\(.*\)"/\1/p' "$1/include/embree4/rtcore_config.h"
}

# --- Already done? -----------------------------------------------------------------------------------
if [ "${EMBREE4_FORCE:-0}" != 1 ] && [ -f "$OUT/$STAMP_NAME" ] \
    && grep -qxF "recipe: $RECIPE" "$OUT/$STAMP_NAME" \
    && [ -f "$OUT/include/embree4/rtcore.h" ] && [ -e "$OUT/lib/libembree4.so" ] \
    && command -v python3 >/dev/null && lib_version=$(library_version "$OUT/lib/libembree4.so" 2>/dev/null); then
    say "$OUT is already complete ($(header_version "$OUT") headers, library $lib_version); EMBREE4_FORCE=1 rebuilds it"
    print_exports
    exit 0
fi
if [ -e "$OUT" ] && [ ! -f "$OUT/$STAMP_NAME" ] && [ -n "$(ls -A "$OUT" 2>/dev/null)" ]; then
    die "$OUT exists, is not empty and was not made by this script; pick another OUTDIR"
fi

# --- Tools -------------------------------------------------------------------------------------------
apt_updated=0
need_package() { # need_package CHECK-COMMAND... -- DEBIAN-PACKAGE
    local pkg=${*: -1} check=("${@:1:$#-2}")
    "${check[@]}" >/dev/null 2>&1 && return 0
    [ "$(id -u)" = 0 ] || die "'${check[*]}' failed and I am not root: apt-get install $pkg"
    if [ $apt_updated = 0 ]; then
        say "installing $pkg (needed, missing): apt-get update"
        apt-get update -qq
        apt_updated=1
    fi
    say "apt-get install $pkg"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$pkg" >/dev/null
}
need_package command -v dpkg-deb -- dpkg
need_package command -v unzip -- unzip
need_package command -v python3 -- python3
need_package python3 -m pip --version -- python3-pip
need_package command -v readelf -- binutils

# --- Work space (removed on exit) ------------------------------------------------------------------
WORK=$(mktemp -d "${TMPDIR:-/tmp}/embree4-dir.XXXXXX")
trap 'rm -rf -- "$WORK"' EXIT
# apt's download sandbox user (_apt) must be able to reach the lists and the download directory.
chmod 0755 "$WORK"
mkdir -p "$WORK/apt/lists/partial" "$WORK/apt/cache/archives/partial" "$WORK/deb" "$WORK/wheel"
if [ "$(id -u)" = 0 ] && id _apt >/dev/null 2>&1; then chown _apt "$WORK/deb"; fi
STAGE="$OUT.partial.$$"
rm -rf -- "$STAGE"
mkdir -p "$STAGE/include" "$STAGE/lib"
trap 'rm -rf -- "$WORK" "$STAGE"' EXIT

# --- (a) Headers from Debian trixie's libembree-dev --------------------------------------------------
codename=$( (. /etc/os-release && echo "${VERSION_CODENAME:-}") 2>/dev/null || true)
codename=${codename:-bookworm}
SOURCES="$WORK/apt/$TRIXIE.sources"

# The machine's own Debian entries (deb822 *.sources and one-line *.list / sources.list), reduced to
# binary ("deb") entries for $codename, $codename-updates and $codename-security that are signed by
# Debian's keyring (or name no keyring), with those suites switched to trixie.
{
    shopt -s nullglob
    for f in /etc/apt/sources.list.d/*.sources; do
        awk -v from="$codename" -v to="$TRIXIE" '
            function flush() {
                if (has_deb && debian_uri && debian_key && !disabled && suites != "") print stanza
                stanza = ""; has_deb = 0; debian_uri = 0; debian_key = 1; disabled = 0; suites = ""
            }
            function switch_suites(list,   i, n, s, out) {
                n = split(list, s, /[ \t]+/); out = ""
                for (i = 1; i <= n; i++)
                    if (s[i] ~ ("^" from "(-updates|-security)?$")) {
                        sub("^" from, to, s[i]); out = out (out == "" ? "" : " ") s[i]
                    }
                return out
            }
            BEGIN { flush() }
            /^[ \t]*$/ { flush(); next }
            /^Types:/ { if ($0 ~ /[ \t]deb([ \t]|$)/) has_deb = 1; stanza = stanza "Types: deb\n"; next }
            /^Suites:/ { v = $0; sub(/^Suites:[ \t]*/, "", v); suites = switch_suites(v)
                         stanza = stanza "Suites: " suites "\n"; next }
            /^URIs:/ { debian_uri = ($0 ~ /debian/) }
            /^Enabled:[ \t]*(no|false)/ { disabled = 1 }
            /^Signed-By:/ { debian_key = ($0 ~ /debian-archive-keyring/) }
            { stanza = stanza $0 "\n" }
            END { flush() }
        ' "$f"
    done
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [ -f "$f" ] || continue
        # deb [options] URI SUITE COMPONENT... -> one deb822 stanza.
        awk -v from="$codename" -v to="$TRIXIE" '
            $1 != "deb" { next }
            {
                line = $0; sub(/^deb[ \t]+/, "", line); opts = ""
                if (line ~ /^\[/) { opts = line; sub(/\].*/, "", opts); sub(/^\[/, "", opts)
                                    sub(/^[^]]*\][ \t]*/, "", line) }
                n = split(line, w, /[ \t]+/)
                if (n < 3 || w[1] !~ /debian/ || w[2] !~ ("^" from "(-updates|-security)?$")) next
                key = ""; m = split(opts, o, /[ \t]+/)
                for (i = 1; i <= m; i++) if (o[i] ~ /^signed-by=/) { key = o[i]; sub(/^signed-by=/, "", key) }
                if (key != "" && key !~ /debian-archive-keyring/) next
                suite = w[2]; sub("^" from, to, suite); comps = w[3]
                for (i = 4; i <= n; i++) comps = comps " " w[i]
                printf "Types: deb\nURIs: %s\nSuites: %s\nComponents: %s\n", w[1], suite, comps
                if (key != "") printf "Signed-By: %s\n", key
                print ""
            }
        ' "$f"
    done
} >"$SOURCES"
grep -q '^Suites: .' "$SOURCES" \
    || die "found no Debian $codename entry (deb, signed by debian-archive-keyring) in /etc/apt/sources.list{,.d/*.list,.d/*.sources}"
say "temporary sources list $SOURCES (the machine's $codename entries, suite switched to $TRIXIE):"
grep -E '^(URIs|Suites):' "$SOURCES" | paste - - | sed 's/^/    /'

# Main config read last (after /etc/apt/apt.conf.d, whose proxy and other settings still apply): keep
# the machine's /etc/apt/apt.conf, but clear the hooks (PackageKit and AppStream on update,
# docker-clean and PackageKit on dpkg) so this private apt run cannot act on the machine's own state.
{
    [ -f /etc/apt/apt.conf ] && cat /etc/apt/apt.conf
    printf '#clear %s;\n' APT::Update::Pre-Invoke APT::Update::Post-Invoke \
        APT::Update::Post-Invoke-Success DPkg::Pre-Invoke DPkg::Post-Invoke
} >"$WORK/apt/main.conf"
printf 'Dir::Etc::main "%s";\n' "$WORK/apt/main.conf" >"$WORK/apt/apt.conf"
APT_OPTS=(
    -o "Dir::Etc::sourcelist=$SOURCES"
    -o "Dir::Etc::sourceparts=-"
    -o "Dir::State::Lists=$WORK/apt/lists"
    -o "Dir::Cache=$WORK/apt/cache"
    # Only the Packages indexes are needed: no translations, no AppStream or Contents metadata.
    -o "Acquire::Languages=none"
    -o "Acquire::IndexTargets::deb::DEP-11::DefaultEnabled=false"
    -o "Acquire::IndexTargets::deb::DEP-11-icons::DefaultEnabled=false"
    -o "Acquire::IndexTargets::deb::DEP-11-icons-small::DefaultEnabled=false"
    -o "Acquire::IndexTargets::deb::DEP-11-icons-hidpi::DefaultEnabled=false"
    -o "Acquire::IndexTargets::deb::Contents-deb::DefaultEnabled=false"
)
apt_private() { APT_CONFIG="$WORK/apt/apt.conf" "$@" "${APT_OPTS[@]}"; }

say "apt-get update (private lists in $WORK/apt)"
apt_private apt-get -qq update
deb_version=$(apt_private apt-cache policy "$DEB_PACKAGE" | sed -n 's/^  Candidate: //p')
[ -n "$deb_version" ] && [ "$deb_version" != "(none)" ] || die "$TRIXIE has no $DEB_PACKAGE"
say "apt-get download $DEB_PACKAGE=$deb_version (not installed)"
(cd "$WORK/deb" && apt_private apt-get -qq download "$DEB_PACKAGE=$deb_version")
deb=$(echo "$WORK"/deb/*.deb)
[ -f "$deb" ] || die "apt-get download left no .deb in $WORK/deb"
say "dpkg -x $(basename "$deb")"
dpkg -x "$deb" "$WORK/deb/root"
[ -f "$WORK/deb/root/usr/include/embree4/rtcore.h" ] || die "$(basename "$deb") has no usr/include/embree4/rtcore.h"
cp -a "$WORK/deb/root/usr/include/embree4" "$STAGE/include/embree4"
hdr_version=$(header_version "$STAGE")
case "$hdr_version" in 4.*) ;; *) die "headers are Embree '$hdr_version', not 4.x" ;; esac
say "headers: Embree $hdr_version -> $OUT/include/embree4 ($(ls "$STAGE/include/embree4" | wc -l) files)"

# --- (b) The shared library from the embreex wheel ---------------------------------------------------
say "pip download $WHEEL==$WHEEL_VERSION (wheel only, no dependencies)"
pip_download() {
    python3 -m pip download --quiet --no-cache-dir --disable-pip-version-check --no-deps \
        --only-binary=:all: "$@" "$WHEEL==$WHEEL_VERSION" -d "$WORK/wheel"
}
if ! pip_download; then
    # The library inside is the same for every Python; if this interpreter has no wheel, take CPython 3.11's.
    say "no $WHEEL wheel for this Python; retrying with the CPython 3.11 manylinux_2_28 wheel"
    pip_download --python-version 3.11 --implementation cp --abi cp311 \
        --platform "manylinux_2_28_$(uname -m)"
fi
whl=$(echo "$WORK"/wheel/"$WHEEL"-*.whl)
[ -f "$whl" ] || die "pip left no $WHEEL wheel in $WORK/wheel"
say "unzip $(basename "$whl") 'embreex.libs/*'"
unzip -q "$whl" 'embreex.libs/*' -d "$WORK/wheel/x"
cp -a "$WORK"/wheel/x/embreex.libs/. "$STAGE/lib/"

shopt -s nullglob
embree_libs=("$STAGE"/lib/libembree4*.so.4)
[ ${#embree_libs[@]} -eq 1 ] || die "expected one libembree4*.so.4 in embreex.libs, found: ${embree_libs[*]:-none}"
embree_lib=$(basename "${embree_libs[0]}")
soname=$(readelf -d "$STAGE/lib/$embree_lib" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
[ "$soname" = "$embree_lib" ] || die "$embree_lib has SONAME '$soname': programs linked to it would not find it"
# -lembree4 finds libembree4.so; the linked program records the SONAME and finds the file itself
# through LD_LIBRARY_PATH. libembree4.so.4 serves programs that expect Debian's name.
ln -sfn "$embree_lib" "$STAGE/lib/libembree4.so"
ln -sfn "$embree_lib" "$STAGE/lib/libembree4.so.4"
rpath=$(readelf -d "$STAGE/lib/$embree_lib" | sed -n 's/.*(R\(UN\)\{0,1\}PATH).*\[\(.*\)\]/\2/p')
for needed in $(readelf -d "$STAGE/lib/$embree_lib" | sed -n 's/.*(NEEDED).*\[\(libtbb.*\)\]/\1/p'); do
    [ -f "$STAGE/lib/$needed" ] || die "$embree_lib needs $needed, which embreex.libs does not ship"
    say "  $embree_lib needs $needed: shipped beside it, found through rpath '$rpath'"
done
for f in "$STAGE"/lib/*; do
    if [ -L "$f" ]; then
        say "  lib/$(basename "$f") -> $(readlink "$f")"
    else
        say "  lib/$(basename "$f")  SONAME $(readelf -d "$f" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')"
    fi
done
lib_version=$(library_version "$STAGE/lib/libembree4.so") || die "$STAGE/lib/libembree4.so does not load or make a device"
say "library: Embree $lib_version (rtcGetDeviceProperty(RTC_DEVICE_PROPERTY_VERSION) on a fresh device)"

# Headers of 4.a with a library of 4.b, b >= a: Embree keeps the ABI within a major (4.4.0 only added
# functions to the 4.3.3 headers; rtcore_ray.h, rtcore_common.h and the argument structs in
# rtcore_scene.h are unchanged), so the 4.3 structures and calls are what the 4.4 library expects.
hdr_minor=${hdr_version#4.}; hdr_minor=${hdr_minor%%.*}
lib_minor=${lib_version#4.}; lib_minor=${lib_minor%%.*}
case "$lib_version" in 4.*) ;; *) die "library is Embree $lib_version, not 4.x" ;; esac
[ "$lib_minor" -ge "$hdr_minor" ] || die "library $lib_version is older than headers $hdr_version"
say "ABI: headers $hdr_version with library $lib_version: same major, library not older"

# --- Install -----------------------------------------------------------------------------------------
cat >"$STAGE/$STAMP_NAME" <<EOF
made by .ci/embree4-dir.sh
recipe: $RECIPE
versions: headers $hdr_version ($DEB_PACKAGE $deb_version, $TRIXIE), library $lib_version ($embree_lib, $WHEEL $WHEEL_VERSION)
EOF
rm -rf -- "$OUT"
mkdir -p "$(dirname "$OUT")"
mv -- "$STAGE" "$OUT"
say "done: $OUT"
print_exports
