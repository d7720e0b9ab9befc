#!/usr/bin/env bash
# Re-split the GPU package bundle (../shared/gpu/make-bundle: .gpu/p1/part.00 + .gpu/p2/part.01) into parts that fit
# one device call beside this tree (a call carries the tracked files + its carried paths, 64 MiB in all):
#   bash tools/gpu/split_bundle.sh            -> .gpu/q1 .. .gpu/qN, each with its part and `keep`
# Then, back to back on one warm machine: call K carries .gpu/qK and runs `bash .gpu/qK/keep`; the call that brings
# the last part unpacks /tmp/gpusite, so the experiment can follow in that call: `... && export PYTHONPATH=/tmp/gpusite:$PWD`.
# The splitting itself, for any bundle (tools/gpu/slim_bundle.sh uses it):
#   bash tools/gpu/split_bundle.sh --parts PREFIX PART_BYTES FILE...   -> .gpu/PREFIX1 .. .gpu/PREFIXN: the files
#   joined, cut into parts of <= PART_BYTES, one per folder with its `keep` (joins the parts, unpacks /tmp/gpusite)
set -euo pipefail

# write_parts PREFIX PART_BYTES FILE...: the parts and their `keep` scripts; prints N
write_parts() {
  local prefix=$1 bytes=$2
  shift 2
  rm -rf .gpu/"$prefix"[0-9]* .gpu/part.*
  cat "$@" | split -b "$bytes" -d -a 2 - .gpu/part.
  local n i=1 p
  n=$(ls .gpu/part.* | wc -l)
  for p in .gpu/part.*; do
    mkdir -p ".gpu/$prefix$i"; mv "$p" ".gpu/$prefix$i/"
    cat > ".gpu/$prefix$i/keep" <<KEEP
#!/usr/bin/env bash
# GPU machine: keeps this part in /tmp/gpuparts; with all $n parts there, unpacks /tmp/gpusite (once per machine).
set -euo pipefail
if [[ -f /tmp/gpusite/.ok ]]; then echo "gpusite already installed"; exit 0; fi
mkdir -p /tmp/gpuparts
for p in .gpu/$prefix*/part.*; do [[ -f "\$p" ]] && cp "\$p" /tmp/gpuparts/ && echo "kept \$p"; done
if [[ \$(ls /tmp/gpuparts | wc -l) -ge $n ]]; then
  cat /tmp/gpuparts/part.* | xz -dc | tar -x -C /tmp
  touch /tmp/gpusite/.ok; rm -rf /tmp/gpuparts; echo "gpusite installed"
fi
KEEP
    chmod +x ".gpu/$prefix$i/keep"; i=$((i + 1))
  done
  echo "$n"
}

if [[ ${1:-} == --parts ]]; then
  (( $# >= 4 )) || { echo "usage: $0 --parts PREFIX PART_BYTES FILE..." >&2; exit 2; }
  shift
  write_parts "$@" > /dev/null
  exit 0
fi

[[ -f .gpu/p1/part.00 && -f .gpu/p2/part.01 ]] || { echo "run ../shared/gpu/make-bundle first" >&2; exit 1; }
tree=$(git ls-files -z | xargs -0 du -cb 2>/dev/null | tail -1 | cut -f1)
room=$(( 64 * 1024 * 1024 - tree - 4 * 1024 * 1024 ))  # 4 MiB for scripts and small carried files
(( room > 5000000 )) || { echo "the tracked tree ($tree B) leaves no room for a bundle part" >&2; exit 1; }
n=$(write_parts q "$room" .gpu/p1/part.00 .gpu/p2/part.01)
echo "tree $tree B; $n parts of <= $room B: carry .gpu/q1 .. .gpu/q$n in $n calls"
