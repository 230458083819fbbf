#!/usr/bin/env python3
"""The 1,000-tail fixture of `fleet update`'s speed target (issue 21): the air-taxi fleet of
examples/fleet-air-taxi with 600 city and 400 regional tails (both in service from day 1) and
10 capacity checks per tail's first pack (every 30 flights up to 300, SOH of the √n law with
a per-tail factor and ±0.005 of noise). Writes DIR/fleet.toml and DIR/checks.csv.

    python3 scripts/fleet-update-fixture.py /tmp/fu1000
    eaplan fleet update --fleet /tmp/fu1000/fleet.toml --checks /tmp/fu1000/checks.csv
"""

import math
import random
import sys
from pathlib import Path

root = Path(__file__).resolve().parents[1]
out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
text = (root / "examples" / "fleet-air-taxi" / "fleet.toml").read_text()
text = text.replace("tails = 24", "tails = 600").replace("tails = 16", "tails = 400")
text = text.replace("in_service_from_year = 2", "")
(out / "fleet.toml").write_text(text)
rng = random.Random(21)
rows = ["tail,flights,soh"]
for group, tails in (("city", 600), ("regional", 400)):
    for t in range(1, tails + 1):
        f = math.exp(0.15 * rng.gauss(0.0, 1.0))
        for k in range(1, 11):
            n = 30 * k
            soh = 1.0 - f * 0.178 * math.sqrt(n / 4688.0) - 0.001 * math.sqrt(n / 10.0)
            rows.append(f"{group}-{t},{n},{soh + rng.uniform(-0.005, 0.005):.4f}")
(out / "checks.csv").write_text("\n".join(rows) + "\n")
