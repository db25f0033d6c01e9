"""Shared by the network tools: writing a network file, the SLS variant's parameters."""
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# viscoelastic variants: E0/Einf and tau_r of the seed paper's thoracic aorta (Table 4;
# Bertaglia et al. 2020, Xiao et al. 2014)
SLS_RATIO = 1.4286
SLS_TAU = 0.02


def write_network(net, name):
    """networks/NAME.json, indented, with number arrays (waveform samples) on one line."""
    s = json.dumps(net, indent=1)
    s = re.sub(r'\[\s*([-0-9.e+,\s]+?)\s*\]',
               lambda m: '[' + ', '.join(x.strip() for x in m.group(1).split(',')) + ']', s)
    (ROOT / "networks" / f"{name}.json").write_text(s + "\n")


def read_network(name):
    return json.loads((ROOT / "networks" / f"{name}.json").read_text())
