# The crumpled 40k-node state of `crumple bench --cases contacts` (node
# spheres, Phi = 0.3, cached in target/bench-cache/) as a LAMMPS data file
# `crumpled.data` and its shell `shell.in`: the same nodes, edges (bonds)
# and hinges (dihedrals), in units of the lattice constant a = h = 1e-4 m.
# Usage: python3 crumpled_sheet.py CACHE.bin SNAPSHOT.vtu
# (SNAPSHOT: any snapshot of the same sheet, for its triangles.)
# Standard library only.
import base64, math, re, struct, sys

cache, snap = sys.argv[1], sys.argv[2]
text = open(snap).read()
m = re.search(r'Name="connectivity" NumberOfComponents="1" format="binary">\s*([A-Za-z0-9+/=]+)', text)
raw = base64.b64decode(m.group(1))
nbytes = struct.unpack('<Q', raw[:8])[0]
conn = struct.unpack('<%dq' % (nbytes // 8), raw[8:8 + nbytes])
tris = [conn[i:i + 3] for i in range(0, len(conn), 3)]
data = open(cache, 'rb').read()
vals = struct.unpack('<%dd' % (len(data) // 8), data)
n = (len(vals) - 4) // 3
assert 3 * n + 4 == len(vals) and max(conn) == n - 1, 'the cache and the snapshot are not the same sheet'
x = [[v / 1e-4 for v in vals[3 * i:3 * i + 3]] for i in range(n)]
c = [v / 1e-4 for v in vals[3 * n:3 * n + 3]]
edges = {}
for t in tris:
    t = [q + 1 for q in t]
    for e in [(t[0], t[1], t[2]), (t[1], t[2], t[0]), (t[2], t[0], t[1])]:
        edges.setdefault((min(e[0], e[1]), max(e[0], e[1])), []).append(e[2])
bonds = list(edges)
dihed = [(o[0], i, j, o[1]) for (i, j), o in edges.items() if len(o) == 2]
# LAMMPS' wall/region refuses nodes outside its sphere: just enclose them.
r = max(math.dist(p, c) for p in x) + 0.5
with open('crumpled.data', 'w') as f:
    f.write('crumpled\n\n%d atoms\n%d bonds\n%d dihedrals\n1 atom types\n1 bond types\n1 dihedral types\n\n' % (n, len(bonds), len(dihed)))
    for k, ax in enumerate('xyz'):
        f.write('%f %f %slo %shi\n' % (c[k] - r - 2, c[k] + r + 2, ax, ax))
    f.write('\nMasses\n\n1 1.0\n\nAtoms # molecular\n\n')
    for k, p in enumerate(x):
        f.write('%d 1 1 %.8f %.8f %.8f\n' % (k + 1, *p))
    f.write('\nBonds\n\n')
    for k, b in enumerate(bonds):
        f.write('%d 1 %d %d\n' % (k + 1, *b))
    f.write('\nDihedrals\n\n')
    for k, d in enumerate(dihed):
        f.write('%d 1 %d %d %d %d\n' % (k + 1, *d))
open('shell.in', 'w').write('region shell sphere %.8f %.8f %.8f %.8f side in\n' % (*c, r))
print(n, 'atoms', len(bonds), 'bonds', len(dihed), 'dihedrals; shell radius', round(r, 3), 'a')
