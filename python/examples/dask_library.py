"""Builds a mocapseg library on a Dask cluster: each task analyses one shard of the captures below a folder
(`mocapseg library build FOLDER -o OUT/shard-I --shard I/N`, every N-th file of the sorted list, as under
Slurm) and writes that shard's take summaries; one small merge step (`mocapseg library merge`) then builds
the vocabulary from the summaries alone, so the motion never travels and the merge's memory grows with the
summaries, not with the captures.

    python python/examples/dask_library.py samples out/lib --shards 4 [--workers 2] [--scheduler tcp://HOST:8786]

The `mocapseg` command must be on every worker's PATH (or MOCAPSEG_BIN names it) and the files on a shared
file system. Prints one JSON line per shard ({"shard": "I/N", "takes": n, "code": exit code}) and the
merge's last line; OUT/library.json is the library. Exits 1 if a shard or the merge failed.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys


def mocapseg_bin():
    return os.environ.get("MOCAPSEG_BIN") or shutil.which("mocapseg") or "mocapseg"


def build_shard(folder, out_dir, index, count, binary):
    """One task: the summaries of shard index/count of the captures below folder. Runs on a worker."""
    shard_dir = os.path.join(out_dir, "shard-%d" % index)
    r = subprocess.run([binary, "library", "build", folder, "-o", shard_dir, "--shard", "%d/%d" % (index, count)],
                       capture_output=True, text=True)
    takes = 0
    summaries = os.path.join(shard_dir, "summaries.jsonl")
    if os.path.exists(summaries):
        with open(summaries) as f:
            takes = sum(1 for line in f if line.strip())
    return {"shard": "%d/%d" % (index, count), "takes": takes, "code": r.returncode, "dir": shard_dir,
            "stderr": r.stderr.strip().splitlines()[-1:] }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("input", help="a folder of captures")
    ap.add_argument("output", help="the library's folder")
    ap.add_argument("--shards", type=int, default=4)
    ap.add_argument("--scheduler", help="a running Dask scheduler's address (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    binary = mocapseg_bin()
    os.makedirs(args.output, exist_ok=True)
    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                                       processes=True, dashboard_address=None)
    try:
        with Client(args.scheduler or cluster) as client:
            futures = [client.submit(build_shard, args.input, args.output, i, args.shards, binary, pure=False)
                       for i in range(1, args.shards + 1)]
            results = client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()
    for r in results:
        print(json.dumps({k: r[k] for k in ("shard", "takes", "code")}))
    merge = subprocess.run([binary, "library", "merge", *[r["dir"] for r in results], "-o", args.output],
                           capture_output=True, text=True)
    print(merge.stderr.strip().splitlines()[-1] if merge.stderr.strip() else "")
    failed = any(r["code"] not in (0,) for r in results) or merge.returncode != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
