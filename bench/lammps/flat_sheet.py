# A triangular-lattice sheet for LAMMPS: harmonic bonds on the edges,
# K(1 + cos phi) dihedrals on the hinges (= K(1 - cos theta) between the
# normals, the Seung hinge), nx x ny nodes, lattice constant 1.
import sys, math
nx, ny = int(sys.argv[1]), int(sys.argv[2])
a = 1.0
pos = []
idx = {}
for j in range(ny):
    for i in range(nx):
        x = i * a + (0.5 * a if j % 2 else 0.0)
        y = j * a * math.sqrt(3) / 2
        idx[(i, j)] = len(pos) + 1
        pos.append((x, y, 0.0))
tris = []
for j in range(ny - 1):
    for i in range(nx - 1):
        if j % 2 == 0:
            t1 = (idx[(i, j)], idx[(i + 1, j)], idx[(i, j + 1)])
            t2 = (idx[(i + 1, j)], idx[(i + 1, j + 1)], idx[(i, j + 1)])
        else:
            t1 = (idx[(i, j)], idx[(i + 1, j)], idx[(i + 1, j + 1)])
            t2 = (idx[(i, j)], idx[(i + 1, j + 1)], idx[(i, j + 1)])
        tris += [t1, t2]
edges = {}
for t in tris:
    for e in [(t[0], t[1], t[2]), (t[1], t[2], t[0]), (t[2], t[0], t[1])]:
        key = (min(e[0], e[1]), max(e[0], e[1]))
        edges.setdefault(key, []).append(e[2])
bonds = list(edges.keys())
dihed = [(opp[0], i, j, opp[1]) for (i, j), opp in edges.items() if len(opp) == 2]
xs = [p[0] for p in pos]; ys = [p[1] for p in pos]
with open('sheet.data', 'w') as f:
    f.write('sheet\n\n%d atoms\n%d bonds\n%d dihedrals\n1 atom types\n1 bond types\n1 dihedral types\n\n' % (len(pos), len(bonds), len(dihed)))
    f.write('%f %f xlo xhi\n%f %f ylo yhi\n-50 50 zlo zhi\n\nMasses\n\n1 1.0\n\nAtoms # molecular\n\n' % (min(xs) - 5, max(xs) + 5, min(ys) - 5, max(ys) + 5))
    for k, p in enumerate(pos):
        f.write('%d 1 1 %.6f %.6f %.6f\n' % (k + 1, p[0], p[1], p[2]))
    f.write('\nBonds\n\n')
    for k, b in enumerate(bonds):
        f.write('%d 1 %d %d\n' % (k + 1, b[0], b[1]))
    f.write('\nDihedrals\n\n')
    for k, d in enumerate(dihed):
        f.write('%d 1 %d %d %d %d\n' % (k + 1, *d))
print(len(pos), 'atoms', len(bonds), 'bonds', len(dihed), 'dihedrals')
