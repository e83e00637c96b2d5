#!/usr/bin/env python3
"""Independent float64 reference values for the noise schedule (docs/design.md, "Noise schedule").

Written from the formulas, sharing no code with the C++ implementation. β is evaluated in
float64 (as the formulas are); everything after that is exact rational arithmetic
(fractions.Fraction) with square roots taken in 50-digit decimals, then rounded to float64. Output: tests/data/schedule_reference.txt
  beta      SCHED N BSTART BEND i  value
  alpha_bar SCHED N BSTART BEND k  value
  posterior SCHED N BSTART BEND k s  c_x0 c_xt sigma
  ddim      SCHED N BSTART BEND k s  x_k x0 value
Usage: python3 tests/ref/schedule_reference.py > tests/data/schedule_reference.txt
"""
import math
from decimal import Decimal, getcontext
from fractions import Fraction

getcontext().prec = 50

CONFIGS = [
    ("linear", 1, 1e-4, 0.02),
    ("linear", 4, 1e-4, 0.02),
    ("linear", 16, 1e-4, 0.02),
    ("linear", 100, 1e-4, 0.02),
    ("linear", 1000, 1e-4, 0.02),
    ("squaredcos_cap_v2", 1, 1e-4, 0.02),
    ("squaredcos_cap_v2", 4, 1e-4, 0.02),
    ("squaredcos_cap_v2", 16, 1e-4, 0.02),
    ("squaredcos_cap_v2", 100, 1e-4, 0.02),
    ("squaredcos_cap_v2", 1000, 1e-4, 0.02),
]


def betas(sched: str, n: int, b0: float, b1: float) -> list:
    if sched == "linear":
        return [b0] if n == 1 else [b0 + (b1 - b0) * (i / (n - 1)) for i in range(n)]

    def abar(t: float) -> float:
        return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2

    return [min(1.0 - abar(i / n) / abar((i - 1) / n), 0.999) for i in range(1, n + 1)]


def sqrt(x: Fraction) -> float:
    return float((Decimal(x.numerator) / Decimal(x.denominator)).sqrt())


def main() -> None:
    for sched, n, b0, b1 in CONFIGS:
        bs = betas(sched, n, b0, b1)
        ab = [Fraction(1)]
        for b in bs:
            ab.append(ab[-1] * (1 - Fraction(b)))
        tag = f"{sched} {n} {b0!r} {b1!r}"
        idx = sorted({1, 2, n // 2, n - 1, n} & set(range(1, n + 1)))
        for i in idx:
            print(f"beta {tag} {i} {bs[i - 1]!r}")
        for k in sorted({0} | set(idx)):
            print(f"alpha_bar {tag} {k} {float(ab[k])!r}")
        step = max(1, n // 4)
        pairs = {(k, s) for k in idx for s in (0, k - 1, k - step, k // 2) if 0 <= s < k}
        for k, s in sorted(pairs):
            ak, as_ = ab[k], ab[s]
            c0 = sqrt(as_) * float((1 - ak / as_) / (1 - ak))
            ct = sqrt(ak / as_ * (1 - as_) ** 2 / (1 - ak) ** 2)
            sigma = sqrt((1 - as_) / (1 - ak) * (1 - ak / as_))
            print(f"posterior {tag} {k} {s} {c0!r} {ct!r} {sigma!r}")
            xk, x0 = Fraction(3, 4), Fraction(-1, 2)
            # DDIM with the ε implied by (x_k, x̂_0): sqrt(ᾱ_s) x0 + sqrt(1-ᾱ_s) (x_k - sqrt(ᾱ_k) x0)/sqrt(1-ᾱ_k)
            dec = lambda f: Decimal(f.numerator) / Decimal(f.denominator)
            val = dec(as_).sqrt() * dec(x0) + (dec(1 - as_) / dec(1 - ak)).sqrt() * (dec(xk) - dec(ak).sqrt() * dec(x0))
            print(f"ddim {tag} {k} {s} {float(xk)!r} {float(x0)!r} {float(val)!r}")


if __name__ == "__main__":
    main()
