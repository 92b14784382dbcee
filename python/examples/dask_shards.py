"""Converts every capture below a folder on a Dask cluster, split into shards as `mocapseg batch --shard I/N`
splits them under Slurm: task I of N converts mocapseg.shard(files, I, N), every N-th file of the sorted list.
Outputs keep each input's path below the folder, with the new extension (as batch names them); a bad file
is reported in one line and the rest go on.

    python python/examples/dask_shards.py samples out/ --shards 4 --to glb [--episodes]

Here the cluster is Dask's LocalCluster (worker processes on this machine); on a real cluster give the
scheduler's address with --scheduler tcp://HOST:8786 and every worker needs mocapseg installed and the
files on a shared file system. Prints one JSON line per shard: {"shard": "I/N", "done": [...], "failed":
[...]}; exits 1 if any file failed.
"""

import argparse
import json
import os
import sys

import mocapseg

EXTENSIONS = (".bvh", ".c3d", ".trc")


def captures(root):
    """The files batch would find below root (recursively: .bvh, .c3d, .trc)."""
    found = []
    for d, _, names in os.walk(root):
        found += [os.path.join(d, n) for n in names if n.lower().endswith(EXTENSIONS)]
    return found


def convert_shard(files, index, count, root, out_dir, to, options):
    """One task: shard index/count of files, each converted below out_dir. Runs on a worker."""
    done, failed = [], []
    for src in mocapseg.shard(files, index, count):
        rel = os.path.splitext(os.path.relpath(src, root))[0] + "." + to
        dst = os.path.join(out_dir, rel)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        try:
            mocapseg.convert(src, dst, **options)
            done.append(dst)
        except mocapseg.MocapsegError as e:
            failed.append(str(e))
    return {"shard": "%d/%d" % (index, count), "done": done, "failed": failed}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("input", help="a folder of captures")
    ap.add_argument("output", help="the output folder")
    ap.add_argument("--shards", type=int, default=4)
    ap.add_argument("--to", default="glb", choices=["glb", "gltf", "usda", "bvh", "c3d", "trc"])
    ap.add_argument("--episodes", action="store_true", help="annotate with segments and episodes")
    ap.add_argument("--scheduler", help="a running Dask scheduler's address (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    files = captures(args.input)
    options = {"episodes": True} if args.episodes else {}
    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                                       processes=True, dashboard_address=None)
    try:
        with Client(args.scheduler or cluster) as client:
            futures = [client.submit(convert_shard, files, i, args.shards, args.input, args.output, args.to,
                                     options, pure=False) for i in range(1, args.shards + 1)]
            results = client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()
    for r in results:
        print(json.dumps(r))
    return 1 if any(r["failed"] for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
