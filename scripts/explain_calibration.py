#!/usr/bin/env python3
"""The measurement behind teach explain's thresholds (docs/EXPLAIN.md): the similarity of each
prompt to its nearest training text, for the prompt lists in docs/explain/ (paraphrases of
training texts, surface variants of them, motions outside the vocabulary, unrelated sentences)
and for every training text against the others. Run with Debian's python3 and the build's
module: PYTHONPATH=build/python /usr/bin/python3 scripts/explain_calibration.py [MODEL]"""

import os
import sys

import numpy as np

import teach

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "explain")


def summary(name, sims):
    s = np.array(sims)
    print(f"{name}: n {len(s)}, min {s.min():.3f}, p10 {np.percentile(s, 10):.3f}, "
          f"median {np.median(s):.3f}, max {s.max():.3f}")


def main():
    model = teach.load(sys.argv[1] if len(sys.argv) > 1 else None)
    vocab = model.vocabulary
    # Each training text against the others: its own row is 1, so the second nearest is the nearest other.
    others = [r["nearest"][1]["similarity"] for r in model.explain(vocab)]
    summary("training texts, nearest other training text", others)
    for name in ("variants", "paraphrases", "outside", "unrelated"):
        prompts = [line.strip() for line in open(os.path.join(HERE, name + ".txt")) if line.strip()]
        reports = model.explain(prompts)
        summary(name, [r["nearest"][0]["similarity"] for r in reports])
        for r in sorted(reports, key=lambda r: r["nearest"][0]["similarity"]):
            n = r["nearest"][0]
            print(f"  {n['similarity']:.3f}  {r['verdict']:5}  {r['prompt']!r} -> {n['text']!r}")


if __name__ == "__main__":
    main()
