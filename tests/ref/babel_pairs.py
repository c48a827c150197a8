#!/usr/bin/env python3
"""Independent reference for TEACH pair extraction from a BABEL json (DEFINITIONS §3).

Prints one JSON object of counts; tests compare it with the C++ `babel_pair_stats`.
Standard library only. Sequence lengths come from `dur` (no AMASS here): int(dur * 30).

Decisions shared with the C++ side (where DEFINITIONS §3 leaves room, the released
TEACH code decides):
  * labels are compared verbatim (no spelling fixes) with the pose names of step 2;
  * segments with the same frame range are one segment whose text is the last one in
    (start, end, file order);
  * frame ends are exclusive for the second action, so a pair covers [a_s, b_e);
  * the overlap split point is int(a_e + over / 2) with over = a_e - b_s for a plain pair
    and over = b_s - a_e (the middle of the overlap) for an overlapping triplet.
"""
import argparse
import json

FPS = 30
POSES = {"t-pose", "a-pose", "t pose", "a pose", "tpose", "apose"}
TRAIN = (15, 750)
EVAL = (15, 100000)


def pairs_of_sequence(labels, seqlen):
    """Returns (segments kept, segments dropped as poses, list of pair keys in order)."""
    raw = []
    for i, lab in enumerate(labels):
        start = int(lab["start_t"] * FPS)
        end = min(int(lab["end_t"] * FPS), seqlen)
        raw.append(((start, end), i, lab["proc_label"]))
    raw.sort()
    kept = [r for r in raw if r[2] not in POSES]
    text = {}
    for rng, _, t in kept:
        text[rng] = t  # a later label of the same range replaces the earlier one
    ranges = list(text)  # first-seen order == sorted order

    found = []
    seen = set()

    def add(key):
        if key not in seen:
            seen.add(key)
            found.append(key)

    for seg in ranges:
        l, r = seg
        before = [s for s in ranges if s[0] < l and s[1] < r and s[1] >= l]
        after = [s for s in ranges if s[0] > l and s[0] <= r and s[1] > r]
        if text[seg] == "transition":
            if l == 0:
                continue
            for a in before:
                for b in after:
                    add((a, seg, b))
        else:
            for a in before:
                if text[a] != "transition":
                    add((a, seg))
            for b in after:
                if text[b] != "transition":
                    add((seg, b))
    return len(kept), len(raw) - len(kept), found


def lengths(key):
    """(frames of action A, frames of B including the transition) for a pair key."""
    if len(key) == 3:
        a, t, b = key
        if a[1] < b[0]:
            len_a = t[0] - a[0] + 1          # A = [a_s, t_s]
            len_t = (b[0] - 1) - (t[0] + 1) + 1  # T = [t_s + 1, b_s - 1]
            len_b = b[1] - b[0]              # B = [b_s, b_e)
            return len_a, len_t + len_b
        over = b[0] - a[1]
    else:
        a, b = key
        over = a[1] - b[0]
    cut = int(a[1] + over / 2)  # A = [a_s, cut], B = [cut + 1, b_e)
    return cut - a[0] + 1, b[1] - (cut + 1)


def within(n, limits):
    return limits[0] <= n <= limits[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("babel_json")
    args = ap.parse_args()
    with open(args.babel_json, encoding="utf-8") as f:
        data = json.load(f)

    st = dict(sequences=0, sequences_with_frame_labels=0, sequences_length_from_dur=0,
              segments=0, segments_dropped_pose=0, pairs_found=0,
              pairs_from_transition=0, pairs_eval=0, pairs_train=0)
    for seq in data.values():
        st["sequences"] += 1
        frame_ann = seq.get("frame_ann")
        if frame_ann is None:
            continue
        st["sequences_with_frame_labels"] += 1
        st["sequences_length_from_dur"] += 1
        seqlen = int(seq["dur"] * FPS)
        kept, dropped, found = pairs_of_sequence(frame_ann["labels"], seqlen)
        st["segments"] += kept
        st["segments_dropped_pose"] += dropped
        for key in found:
            st["pairs_found"] += 1
            st["pairs_from_transition"] += len(key) == 3
            n_a, n_b = lengths(key)
            st["pairs_eval"] += within(n_a, EVAL) and within(n_b, EVAL)
            st["pairs_train"] += within(n_a, TRAIN) and within(n_b, TRAIN)
    print(json.dumps(st, sort_keys=True))


if __name__ == "__main__":
    main()
