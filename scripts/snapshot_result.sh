#!/usr/bin/env bash
# Snapshot a running result's finished stages onto a side branch, without touching the work tree or the index.
#
#   bash scripts/snapshot_result.sh <name> [branch]      # default branch: wip/results
#
# `recipes/reproduce.py result=<name>` writes each finished stage (an evolve's seed folder, then the comparison)
# under docs/results/<name>/. Committing a half-run result to main would break the committed-tables tests, so a
# long run is snapshotted here instead, e.g. every minute from a loop beside it:
#
#   while kill -0 "$pid" 2>/dev/null; do sleep 60; bash scripts/snapshot_result.sh <name>; done
#
# To resume on another machine: git checkout <branch> -- docs/results/<name> conf/result/<name>.yaml, then the
# same reproduce command (it reuses the committed stages after checking their configs). Commit the result to
# main once it is whole.
set -euo pipefail
cd "$(dirname "$0")/.."
name=$1
branch=${2:-wip/results}
index=$(mktemp)
trap 'rm -f "$index"' EXIT
export GIT_INDEX_FILE=$index
parent=$(git rev-parse -q --verify "refs/heads/$branch" || git rev-parse HEAD)
git read-tree "$parent"
git add -A "docs/results/$name" "conf/result/$name.yaml"
tree=$(git write-tree)
if [ "$tree" != "$(git rev-parse "$parent^{tree}")" ]; then
  commit=$(git commit-tree "$tree" -p "$parent" -m "wip: $name's stages as of $(date -u +%Y-%m-%dT%H:%M)Z")
  git update-ref "refs/heads/$branch" "$commit"
  echo "snapshot of $name: $branch at $commit"
fi
