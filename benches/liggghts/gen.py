import sys, math
n = int(sys.argv[1]); side = round(n ** (1/3))
r = 1e-3; a = 2.2 * r
L = side * a
# deterministic jitter: a fixed hash of the index, +-0.05 r in x and y
def jit(i, k):
    h = (i * 2654435761 + k * 40503) % 2**32
    return (h / 2**32 - 0.5) * 0.1 * r
with open(f"spheres_{n}.data", "w") as f:
    f.write("LIGGGHTS data file: spheres on a jittered cubic lattice\n\n")
    f.write(f"{side**3} atoms\n1 atom types\n\n")
    f.write(f"0 {L} xlo xhi\n0 {L} ylo yhi\n0 {L*3} zlo zhi\n\nAtoms\n\n")
    i = 0
    for kz in range(side):
        for ky in range(side):
            for kx in range(side):
                x = (kx + 0.5) * a + jit(i, 0); y = (ky + 0.5) * a + jit(i, 1); z = (kz + 0.5) * a + r
                # id type diameter density x y z
                f.write(f"{i+1} 1 {2*r} 2500 {x:.9e} {y:.9e} {z:.9e}\n")
                i += 1
print(L)
