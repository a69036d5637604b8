#!/usr/bin/env python3
"""Seed inputs of the robot-file fuzz target (tests/robot/fuzz/), from the robot files
as they are: each file verbatim, and from the shipped one every variant the reader
must refuse with its reason (a section left out, an unknown key in a section, each
value out of its range or of the wrong type) plus a file cut short.

Usage: scripts/robot_fuzz_seeds.py OUT_DIR ROBOT_YAML...   (the first file is varied)
"""
import copy
import hashlib
import os
import sys

import yaml


def write(out_dir, text):
    data = text.encode()
    with open(os.path.join(out_dir, hashlib.sha1(data).hexdigest()), "wb") as f:
        f.write(data)


def leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, path + (k,))
    else:
        yield path


def with_value(doc, path, value):
    d = copy.deepcopy(doc)
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return d


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out_dir, files = sys.argv[1], sys.argv[2:]
    os.makedirs(out_dir, exist_ok=True)
    for path in files:
        write(out_dir, open(path).read())
    text = open(files[0]).read()
    doc = yaml.safe_load(text)
    dump = lambda d: yaml.safe_dump(d, sort_keys=False)
    for section in doc:
        write(out_dir, dump({k: v for k, v in doc.items() if k != section}))
        if isinstance(doc[section], dict):
            write(out_dir, dump(with_value(doc, (section, "unknown_key_m"), 1.0)))
    for path in leaves(doc):
        value = doc
        for k in path:
            value = value[k]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            write(out_dir, dump(with_value(doc, path, -1e9)))
            write(out_dir, dump(with_value(doc, path, "x")))
        elif isinstance(value, list) and value and isinstance(value[0], (int, float)):
            write(out_dir, dump(with_value(doc, path, value[:-1])))
    write(out_dir, text[: len(text) // 2])


if __name__ == "__main__":
    main()
