#!/usr/bin/env python3
"""No layer of the library calls up (docs/architecture.md, "Layers").

usage: check_layers.py NM LAYER=OBJ[:OBJ...] ...   (the layers bottom up)

Include paths keep a layer from including a header above it, but the public
headers declare functions that any layer could call while a higher layer
defines them. This reads the object files: a symbol a layer uses but does
not define must not be defined by a layer above it.
"""
import subprocess
import sys


def symbols(nm, objects, flags):
    out = subprocess.run([nm, *flags, "--format=posix", *objects], check=True,
                         capture_output=True, text=True).stdout
    found = set()
    for line in out.splitlines():
        fields = line.split()
        if len(fields) >= 2 and not line.endswith(":"):
            found.add(fields[0])
    return found


def main(argv):
    nm = argv[1]
    layers = []
    for spec in argv[2:]:
        name, _, objects = spec.partition("=")
        layers.append((name, [o for o in objects.split(":") if o]))
    defined = [symbols(nm, objs, ["--defined-only"]) for _, objs in layers]
    problems = 0
    for i, (name, objects) in enumerate(layers):
        used = symbols(nm, objects, ["--undefined-only"])
        for j in range(i + 1, len(layers)):
            upward = sorted(used & defined[j])
            for symbol in upward[:10]:
                print(f"layer {name} uses {symbol}, defined in the layer above it, {layers[j][0]}")
            problems += len(upward)
    if problems:
        print(f"{problems} upward calls")
        return 1
    print(f"{len(layers)} layers, no upward call")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
