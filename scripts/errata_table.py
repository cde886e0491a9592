"""Print the paper-versus-corrected term table of docs/errata.md for Tables 1 and 3."""

from pipesim import load_params
from pipesim.study.errata import TYPICAL_STATES, errata_table, format_table

for name, state in TYPICAL_STATES.items():
    print(f"\n### {name}: state (phi, phi_dot, alpha, alpha_dot) = "
          + ", ".join(f"{v:.4g}" for v in state) + " (the reference at t = 2 s), vertical pipe\n")
    print(format_table(errata_table(load_params(name), state)))
