#!/usr/bin/env bash
# Fetches real-world triangle meshes (tessellated CAD parts, ship hulls, a projectile, scanned models, CFD
# geometry) out of Debian packages, for trying sheen on something other than synthetic panels.
#
#   scripts/fetch_real_meshes.sh [OUT_DIR]        (default /work/cache/realmeshes)
#
# Writes OUT_DIR/<name>.<ext> (plain, uncompressed files in the format the package ships: OFF, OBJ or STL),
# OUT_DIR/SOURCES.tsv (name, package, version, path in the package, sha256) and keeps the .deb files in
# OUT_DIR/debs so that a second run downloads nothing. Nothing is installed: `apt-get download` and
# `dpkg-deb` work as any user. Only `apt-get update` needs root, and only on a machine whose package lists
# are missing; the script runs it by itself when it is root and a download fails.
#
# The package versions are pinned (Debian 12 "bookworm"), and so is the sha256 of every mesh. If the
# archive no longer has a pinned version, the script warns, takes the current one and warns again for every
# mesh whose checksum changed. The STL files are triangle soups; sheen's exact weld on load closes all of them
# up (no --weld EPS needed). The notes column below says which meshes are open or non-manifold.
#
# Needs: apt-get, dpkg-deb, tar, gzip, sha256sum.
set -euo pipefail

out="${1:-/work/cache/realmeshes}"
debs="$out/debs"
mkdir -p "$out" "$debs"
out="$(cd "$out" && pwd)"
debs="$out/debs"

warn() { printf 'fetch_real_meshes: warning: %s\n' "$*" >&2; }
die() { printf 'fetch_real_meshes: error: %s\n' "$*" >&2; exit 1; }
for tool in apt-get dpkg-deb tar gzip sha256sum; do
  command -v "$tool" > /dev/null || die "$tool not found"
done

# The packages: name and pinned version.
declare -A pinned=(
  [libcgal-demo]=5.5.1-2
  [openfoam-examples]=1912.200626-1
  [gmsh-doc]=4.8.4+ds2-3
)

# The meshes. Columns: output name | package | path in the package (a path inside a tarball that the package
# ships is written TARBALL::MEMBER; a .gz file is gunzipped) | sha256 of the written file | notes.
meshes() {
  cat <<'MESHES'
fandisk.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/fandisk.off|edffb263f037b023757259befd5532fccb48bdc3c35a1da2e11e235a647bd050|CAD, sharp creases, closed, 12946 T
anchor.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/anchor.off|5009b3400b73ef199b6ac9a24a27f4f76e1aa7b71d957a50cb6dcbe09868ff3b|CAD, genus 4, long thin triangles, closed, 1050 T
blade.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/blade.off|088832ae983887c8ed7a3eaf1993eff172edcf35adc2811f9237b635fb2d2798|turbine blade, thin part, slivers, open, 16222 T
mech-holes-shark.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/mech-holes-shark.off|2ad3d8fb970b319eb8a32040664c25d4e01370f20ad57f4fde5c63fef3b6cca9|mechanical part with holes, open, 10192 T
bunny.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/bunny00.off|ab651cb04955c161efaeb079035a1e5e1f0e0d1f816a2df67beaea68f393ff2b|scanned, closed, 75408 T
armadillo.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/armadillo.off|6f7f3ca1abc506569466b72f2f59d49493a284e7376d7a7e23c08115ec8cec4e|scanned, closed, 52000 T
man.off|libcgal-demo|usr/share/doc/libcgal-dev/data.tar.gz::data/meshes/man.off|9f04482c1028de539f02319c476d6c95141e9fbc389e9d469041ab63096de5d4|human figure, scanned, closed, folded faces of its own, 34986 T
dtc-hull.stl|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/DTC-scaled.stl.gz|887052c1ed7cc680e11f81f4e86ad7e6ce9d04ea62e8c2148deb5b98c599787c|container ship hull, ASCII STL soup, closed after weld, 116062 T
wigley-hull.stl|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/wigley.stl.gz|17f7102a545697ea511ec7f3877ad8a22a24c49f72007e5ac16da891b4cf4e3f|Wigley hull, ASCII STL soup, open, 4 non-manifold edges, 12896 T
bullet.stl|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/bullet.stl.gz|25f65425a6317c01ddc548e1cfcab461fd6ea82faa2267cbd37b540d42af8cf4|projectile, ASCII STL soup, closed after weld, 27752 T
flange.stl|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/flange.stl.gz|f56e10e87aa1753ec381afcd4018a56ae23b6b5182de9f314ad01313bcf994f3|CAD flange, genus 4, ASCII STL soup, closed after weld, 6468 T
motorbike.obj|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/motorBike.obj.gz|d0417fdb5a20c51e9d8b9347c3c1d04f473c24e2b3f67f95d601a9f8ee4e7956|67 CAD parts, overlapping, duplicate faces, non-manifold, 331653 T
helmet.obj|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/motorBike-passenger-helmet.obj.gz|776ad71a455b760440a43174041de3edd1250592e10706b3c582ea66857841ee|smooth helmet, open, 12172 T
propeller-tip.obj|openfoam-examples|usr/share/doc/openfoam-examples/examples/resources/geometry/propellerTip.obj.gz|934dea94b5c575fa1c95e6094ded531343338110e3271f953c9cf8e8c459571f|propeller blade tip, thin, open, 33432 T
aneurysm.stl|gmsh-doc|usr/share/doc/gmsh-doc/doc/gmsh/demos/api/aneurysm_data.stl.gz|1615f9774dd03c916283ebb38f3440de3042718281e87036ed73b650086eae3a|scanned blood vessel, ASCII STL soup, open (cut ends), 20294 T
MESHES
}

# fetch_deb PACKAGE: sets deb to the cached .deb of PACKAGE, downloading it first if needed.
did_update=0
download() { # download PKG[=VERSION] into $debs
  (cd "$debs" && apt-get download "$1" > /dev/null 2> "$debs/.apt.err") && return 0
  if [ "$(id -u)" = 0 ] && [ "$did_update" = 0 ]; then
    did_update=1
    apt-get update > /dev/null 2>&1 || warn "apt-get update failed"
    (cd "$debs" && apt-get download "$1" > /dev/null 2> "$debs/.apt.err") && return 0
  fi
  return 1
}
fetch_deb() {
  local pkg="$1" ver="${pinned[$1]}"
  # apt names the file PKG_VERSION_ARCH.deb, an epoch's ':' written %3a.
  local glob="$debs/${pkg}_${ver//:/%3a}_*.deb"
  deb="$(compgen -G "$glob" | head -n1 || true)"
  if [ -z "$deb" ]; then
    if download "$pkg=$ver"; then
      deb="$(compgen -G "$glob" | head -n1 || true)"
    else
      warn "$pkg $ver is not available: $(tr '\n' ' ' < "$debs/.apt.err")"
      deb="$(ls -t "$debs/${pkg}"_*.deb 2> /dev/null | head -n1 || true)"
      if [ -z "$deb" ]; then
        download "$pkg" || die "apt-get download $pkg failed: $(cat "$debs/.apt.err")
(run 'apt-get update' as root if this machine has no package lists)"
        deb="$(ls -t "$debs/${pkg}"_*.deb | head -n1)"
      fi
      warn "using $(basename "$deb") instead"
    fi
  fi
  [ -n "$deb" ] && [ -f "$deb" ] || die "no .deb for $pkg in $debs"
}

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# member DEB PATH: writes the file PATH of the package DEB to stdout.
member() { dpkg-deb --fsys-tarfile "$1" | tar -xOf - "./$2"; }

# extract DEB SPEC DEST: SPEC is PATH or TARBALL::MEMBER; a .gz result is gunzipped.
extract() {
  local deb="$1" spec="$2" dest="$3" path inner tarball
  if [[ "$spec" == *::* ]]; then
    path="${spec%%::*}"; inner="${spec#*::}"
    # Each inner tarball is taken out of its package once per run.
    tarball="$tmp/$(basename "$deb").$(printf '%s' "$path" | tr '/' '_')"
    [ -f "$tarball" ] || member "$deb" "$path" > "$tarball"
    case "$path" in
      *.tar.gz | *.tgz) tar -xzOf "$tarball" "$inner" ;;
      *) tar -xOf "$tarball" "$inner" ;;
    esac > "$dest.part"
    path="$inner"
  else
    path="$spec"
    member "$deb" "$path" > "$dest.part"
  fi
  if [[ "$path" == *.gz ]]; then
    gzip -dc < "$dest.part" > "$dest.part2" && mv "$dest.part2" "$dest.part"
  fi
  mv "$dest.part" "$dest"
}

sources="$tmp/SOURCES.tsv"
printf 'name\tpackage\tversion\tpath\tsha256\n' > "$sources"
count=0
changed=0
while IFS='|' read -r name pkg spec want notes; do
  [ -z "$name" ] && continue
  dest="$out/$name"
  fetch_deb "$pkg"
  ver="$(dpkg-deb -f "$deb" Version)"
  if [ -f "$dest" ] && [ "$want" != - ] && [ "$(sha256sum < "$dest" | cut -d' ' -f1)" = "$want" ]; then
    : # already there and as pinned
  else
    extract "$deb" "$spec" "$dest"
  fi
  sum="$(sha256sum < "$dest" | cut -d' ' -f1)"
  if [ "$want" != - ] && [ "$sum" != "$want" ]; then
    warn "$name: sha256 $sum differs from the pinned $want ($pkg $ver)"
    changed=$((changed + 1))
  fi
  printf '%s\t%s\t%s\t%s\t%s\n' "$name" "$pkg" "$ver" "$spec" "$sum" >> "$sources"
  count=$((count + 1))
done < <(meshes)
mv "$sources" "$out/SOURCES.tsv"
rm -f "$debs/.apt.err"
printf 'fetch_real_meshes: %d meshes in %s (%s)\n' "$count" "$out" \
  "$([ "$changed" = 0 ] && echo 'all as pinned' || echo "$changed differ from the pinned checksums")"
