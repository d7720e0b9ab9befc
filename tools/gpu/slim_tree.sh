#!/usr/bin/env bash
# A device call carries the whole tracked tree (64 MiB per call with the package parts). What the GPU run needs is
# the code, the robot and the CAMP dataset; docs/ (plots, video, curves) and resources/policies/ (14 MB per policy)
# stay here. `on` switches the checkout to a local branch without them (they stay on disk, ignored) and copies the
# checkpoint to resume into .out/resume/ (carry it: `carry: [".gpu/s2", ".out/resume"]`); `off` switches back.
#   bash tools/gpu/slim_tree.sh on [CHECKPOINT]     # default resources/policies/go1_gaits/model.pt
#   bash tools/gpu/slim_tree.sh off
set -euo pipefail
root=$(git rev-parse --show-toplevel)
cd "$root"
exclude=.git/info/exclude
case "${1:-}" in
  on)
    [[ -z $(git status --porcelain --untracked-files=no) ]] || { echo "commit first: the tree has changes" >&2; exit 1; }
    ckpt=${2:-resources/policies/go1_gaits/model.pt}
    rm -rf .out/resume && mkdir -p .out/resume
    cp "$ckpt" "$(dirname "$ckpt")"/env.yaml "$(dirname "$ckpt")"/train.yaml .out/resume/
    git switch -q -C gpu-slim
    git rm -r -q --cached docs resources/policies
    git commit -q -m "gpu-slim: the tree a device call carries (local branch, never merged)"
    printf '/docs/\n/resources/policies/\n' >> "$exclude"
    echo "tracked tree: $(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1) B; resume from .out/resume/$(basename "$ckpt")"
    ;;
  off)
    sed -i '\#^/docs/$#d; \#^/resources/policies/$#d' "$exclude"
    git switch -q -f main  # docs/ and resources/policies/ come back from main (same content as on disk)
    git branch -q -D gpu-slim
    git status --short | head
    ;;
  *)
    echo "usage: $0 on [CHECKPOINT] | off" >&2; exit 2
    ;;
esac
