# Per-trial VQF 2.1 (defaults, the `vqf` package from PyPI: pip install vqf numpy) on the BROAD
# subset with the benchmark's metric, and VQF's time per 9D sample (updateBatch, C++), for
# comparison with dlkf only. Data: Laidig et al., Data 6(7):72, 2021, CC BY 4.0.
#   python3 scripts/vqf-broad.py [DATA_DIR]
import glob, gzip, os, sys, time
import numpy as np
from vqf import VQF
def qmul(a, b):
    w1,x1,y1,z1 = a.T; w2,x2,y2,z2 = b.T
    return np.stack([w1*w2-x1*x2-y1*y2-z1*z2, w1*x2+x1*w2+y1*z2-z1*y2, w1*y2-x1*z2+y1*w2+z1*x2, w1*z2+x1*y2-y1*x2+z1*w2], 1)
rows = []
data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..', '..', 'shared', 'data', 'broad')
ns = []
for f in sorted(glob.glob(os.path.join(data, '*.csv.gz'))):
    d = np.genfromtxt(gzip.open(f), delimiter=',', names=True)
    gyr = np.stack([d['gx'], d['gy'], d['gz']], 1).copy(order='C')
    acc = np.stack([d['ax'], d['ay'], d['az']], 1).copy(order='C')
    mag = np.stack([d['mx'], d['my'], d['mz']], 1).copy(order='C')
    t0 = time.perf_counter()
    q = VQF(1/285.714285714).updateBatch(gyr, acc, mag)['quat9D']
    ns.append((time.perf_counter() - t0) / len(gyr) * 1e9)
    gt = np.stack([d['qw'], d['qx'], d['qy'], d['qz']], 1)
    e = qmul(q, gt * np.array([1, -1, -1, -1]))
    ok = (d['movement'] == 1) & np.all(np.isfinite(gt), 1)
    w = np.abs(e[ok, 0]); z = e[ok, 3]
    tot = 2*np.arccos(np.clip(w, 0, 1)); head = 2*np.arctan(np.abs(z/e[ok,0])); inc = 2*np.arccos(np.clip(np.sqrt(e[ok,0]**2+z**2), 0, 1))
    r = [np.degrees(np.sqrt(np.mean(x**2))) for x in (tot, head, inc)]
    rows.append(r); print(f"{os.path.basename(f)[:-7]:48s} {r[0]:6.2f} {r[1]:6.2f} {r[2]:6.2f}")
m = np.mean(rows, 0); print(f"{'MEAN':48s} {m[0]:6.2f} {m[1]:6.2f} {m[2]:6.2f}")
print(f"VQF updateBatch: median {np.median(ns):.0f} ns per 9D sample (batch call, C++)")
