#!/usr/bin/env python3
"""The layer graph of src/teach, read from the includes and held against cmake/layers.cmake.

Prints each layer with the layers it includes and its level (1: includes no other layer), and
fails (exit 1) where an include is not among the layers cmake/layers.cmake lets it use, where the
includes form a cycle, or where the graph is deeper than --max-levels. Usage:
  scripts/layers.py [--max-levels N] [--markdown] [--check-doc docs/ARCHITECTURE.md]
(run from anywhere; reads the checkout). --check-doc: fails where the doc's table between its
"layers:begin" and "layers:end" lines is not what --markdown prints.
"""
import argparse, collections, os, re, sys

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
ap = argparse.ArgumentParser()
ap.add_argument('--max-levels', type=int, default=9)
ap.add_argument('--markdown', action='store_true', help='a table for docs/ARCHITECTURE.md')
ap.add_argument('--check-doc', help='a markdown file whose layers table must match')
args = ap.parse_args()

cmake = open(os.path.join(root, 'cmake/layers.cmake')).read()
order = re.search(r'set\(TEACH_LAYER_ORDER([^)]*)\)', cmake).group(1).split()
uses = {l: [u for u in re.search(r'set\(TEACH_LAYER_USES_' + l + r'([^)]*)\)', cmake).group(1).split() if u != '""'] for l in order}

def closure(l):
    seen, todo = set(), [l]
    while todo:
        x = todo.pop()
        if x not in seen:
            seen.add(x)
            todo += uses[x]
    return seen

includes = collections.defaultdict(set)
where = {}
for layer in order:
    d = os.path.join(root, 'src/teach', layer)
    for f in sorted(os.listdir(d)):
        if not f.endswith(('.h', '.cpp')):
            continue
        for n, line in enumerate(open(os.path.join(d, f)), 1):
            m = re.match(r'\s*#include "teach/([a-z_]+)/', line)
            if m and m.group(1) != layer:
                includes[layer].add(m.group(1))
                where.setdefault((layer, m.group(1)), f'src/teach/{layer}/{f}:{n}')
bad = []
for layer in order:
    for dep in sorted(includes[layer]):
        if dep not in closure(layer):
            bad.append(f'{where[(layer, dep)]}: layer {layer} includes {dep}, which cmake/layers.cmake does not let it use')
level = {}
def lvl(l, stack=()):
    if l in stack:
        bad.append('include cycle: ' + ' -> '.join(stack + (l,)))
        return 0
    if l not in level:
        level[l] = 1 + max([lvl(d, stack + (l,)) for d in includes[l]], default=0)
    return level[l]
for l in order:
    lvl(l)
depth = max(level.values())
table = ['| level | layer | includes |', '|---|---|---|'] + [
    f'| {level[l]} | {l} | {", ".join(sorted(includes[l], key=order.index)) or "-"} |'
    for l in sorted(order, key=lambda x: (level[x], order.index(x)))]
if args.check_doc:
    lines = open(args.check_doc).read().splitlines()
    begin = [i for i, x in enumerate(lines) if 'layers:begin' in x]
    end = [i for i, x in enumerate(lines) if 'layers:end' in x]
    if not begin or not end or lines[begin[0] + 1:end[0]] != table:
        bad.append(f'{args.check_doc}: its layers table is not what scripts/layers.py --markdown prints')
if args.markdown:
    print('\n'.join(table))
elif not args.check_doc:
    for l in sorted(order, key=lambda x: (level[x], order.index(x))):
        print(f'{level[l]:2d} {l:9s} -> {" ".join(sorted(includes[l], key=order.index))}')
    print(f'{len(order)} layers on {depth} levels')
if depth > args.max_levels:
    bad.append(f'{depth} levels, more than {args.max_levels}')
for b in bad:
    print('layers: ' + b, file=sys.stderr)
sys.exit(1 if bad else 0)
