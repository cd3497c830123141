cd /work/main
# before: /tmp/before, a git worktree of b805edf (the commit before the change); after: the work tree
for r in 1 2 3; do
  for b in before after; do
    echo "== round $r $b $(date +%T) load $(cut -d' ' -f1 /proc/loadavg)"
    if [ $b = before ]; then (cd /tmp/before && PYTHONPATH=/tmp/before /work/main/.venv/bin/python bench/bench_wrapper.py --tasks taxi,hopper);
    else .venv/bin/python bench/bench_wrapper.py --tasks taxi,hopper; fi
  done
done
echo DONE
