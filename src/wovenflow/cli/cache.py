"""``wovenflow cache``: list, verify and garbage-collect the store (gc is offline mark-and-sweep)."""

from __future__ import annotations

import argparse
import json

from wovenflow.runtime.store import DEFAULT_STORE, ArtifactStore


def run(args: argparse.Namespace) -> int:
    """Dispatch ``ls`` / ``verify`` / ``gc``."""
    store = ArtifactStore(args.store or DEFAULT_STORE)
    if args.action == "ls":
        count = 0
        for stage, key in store.entries():
            manifest = store.manifest(stage, key)
            print(f"{stage:20s} {key[:16]}  {manifest.get('seconds', 0):8.2f} s  {manifest.get('created', '')}")
            count += 1
        print(f"{count} artifacts in {store.root}")
        return 0
    if args.action == "verify":
        bad = 0
        total = 0
        for stage, key in store.entries():
            total += 1
            problems = store.verify(stage, key)
            if problems:
                bad += 1
                store.quarantine(stage, key)  # never read again; the next run recomputes it
                print(f"BAD {stage}/{key}: {'; '.join(problems)} (moved to quarantine/)")
        print(f"{total} artifacts checked, {bad} bad" + (": the next run recomputes them" if bad else ""))
        return 1 if bad else 0
    # gc: roots are every ref plus what the last N closed runs touched.
    keep: set[tuple[str, str]] = set()
    for entries in store.refs().values():
        keep.update((e[0], e[1]) for e in entries)
    for run_id in store.runs()[-args.keep_runs :]:
        for event in store.run_log(run_id):
            if event.get("key"):
                keep.add((event["stage"], event["key"]))
    doomed = [e for e in store.entries() if e not in keep]
    for stage, key in doomed:
        if not args.dry_run:
            store.delete(stage, key)
    cleaned = 0 if args.dry_run else store.clean_tmp()
    print(json.dumps({"kept": len(keep), "deleted": len(doomed), "tmp_cleaned": cleaned, "dry_run": args.dry_run}))
    return 0
