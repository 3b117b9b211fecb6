#!/usr/bin/env python3
"""Leave-one-source-out evaluation of discovered classes on recorded tracks.

For every value of the `source` column of the given files (jmpp's recorded layout,
`track_id,t,lat,lon,alt_m,label,source`): discover classes on the tracks of every other source
(`jmpp profile --discover --truth-column label --save-classes`, which names each class after
its members' most common label), classify the left-out source's tracks with that library
(`jmpp profile --classes`), and count a track right when its class's name, without a ` 2`,
` 3`, … suffix, is its label. Scored: tracks with at least --min-rows rows and a class.

    JMPP=target/release/jmpp python3 scripts/leave-one-source-out.py \
        $(ls ../shared/data/real/*.csv | grep -v _vessels) --measurement-noise 100

Prints one row per source and the share right over all of them, beside the share a trivial
answer gets (every track the most common label of the other sources' tracks), and the share
over the tracks whose kind the other sources have at all (a kind recorded by one source only
cannot be learned without it). A track left without a class counts as wrong.
"""
import argparse
import collections
import csv
import json
import os
import re
import subprocess
import sys
import tempfile


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+")
    parser.add_argument("--min-rows", type=int, default=100)
    parser.add_argument("--measurement-noise", default="100")
    parser.add_argument("--min-samples", default=None,
                        help="passed to the discovery (default: jmpp's)")
    args = parser.parse_args()
    jmpp = os.environ.get("JMPP", "target/release/jmpp")
    header, rows = None, []
    for path in args.files:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            h = next(reader)
            if header is None:
                header = h
            if h != header:
                sys.exit(f"{path}: header {h} is not {header}")
            rows.extend(reader)
    source_col, label_col, id_col = header.index("source"), header.index("label"), 0
    by_source = collections.defaultdict(list)
    for r in rows:
        by_source[r[source_col]].append(r)
    results = []
    total_right = total = trivial_right = 0
    # Over the left-out tracks whose kind the other sources have at all.
    total_seen = total_seen_right = 0
    per_kind = collections.defaultdict(lambda: [0, 0])
    with tempfile.TemporaryDirectory() as tmp:
        for source in sorted(by_source):
            train = os.path.join(tmp, "train.csv")
            test = os.path.join(tmp, "test.csv")
            labels_train = collections.Counter()
            with open(train, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(header)
                for s, rs in by_source.items():
                    if s != source:
                        w.writerows(rs)
                        labels_train.update({r[id_col]: r[label_col] for r in rs}.values())
            with open(test, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(header)
                w.writerows(by_source[source])
            library = os.path.join(tmp, "lib.json")
            common = ["--measurement-noise", args.measurement_noise]
            if args.min_samples is not None:
                common += ["--min-samples", args.min_samples]
            subprocess.run(
                [jmpp, "profile", train, "--discover", "--truth-column", "label",
                 "--save-classes", library, "-o", os.path.join(tmp, "d.csv"),
                 "--format", "json"] + common,
                check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            out = subprocess.run(
                [jmpp, "profile", test, "--classes", library, "-o",
                 os.path.join(tmp, "c.csv"), "--format", "json"],
                check=True, capture_output=True, text=True)
            label_of = {r[id_col]: r[label_col] for r in by_source[source]}
            majority = labels_train.most_common(1)[0][0]
            right = n = trivial = 0
            seen = seen_right = 0
            for t in json.loads(out.stdout)["tracks"]:
                if t["rows"] < args.min_rows:
                    continue
                label = label_of.get(t["track_id"].split("#")[0])
                # No class (too few samples, or no class of its group): wrong, not dropped.
                kind = re.sub(r" \d+$", "", t["class"]) if t["class"] else None
                n += 1
                right += kind == label
                per_kind[label][0] += 1
                per_kind[label][1] += kind == label
                trivial += majority == label
                if label in labels_train:
                    seen += 1
                    seen_right += kind == label
            results.append((source, n, right, trivial, seen, seen_right))
            total += n
            total_right += right
            trivial_right += trivial
            total_seen += seen
            total_seen_right += seen_right
    width = max(len(s) for s, *_ in results)
    for source, n, right, trivial, seen, _ in results:
        share = f"{right / n:.2f}" if n else "  - "
        unseen = "" if seen == n else f"  ({n - seen} of a kind no other source has)"
        print(f"{source:<{width}}  {n:>4} tracks  right {right:>4} ({share}){unseen}")
    if total:
        print(f"all sources: {total_right} of {total} right ({total_right / total:.3f}); "
              f"trivial answer (the other sources' most common label): "
              f"{trivial_right / total:.3f}")
    print("per kind: " + ", ".join(
        f"{k} {r} of {n}" for k, (n, r) in sorted(per_kind.items())))
    if total_seen:
        print(f"tracks of a kind the other sources have: {total_seen_right} of {total_seen} "
              f"right ({total_seen_right / total_seen:.3f})")


if __name__ == "__main__":
    main()
