"""docs/lab-io.md shows the UDP datagram layout exactly as the firmware declares it
(rths-target --udp-layout prints the tables from RTHS_UDP_CMD_FIELDS /
RTHS_UDP_MEAS_FIELDS of firmware/include/rths/hal_udp.h): a lab's controller is written
from that page, so it must not drift from the code."""
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TARGET = ROOT / "build" / "bin" / "rths-target"


@pytest.mark.skipif(not TARGET.exists(), reason="rths-target not built (make build)")
def test_doc_has_the_layout_tables_verbatim():
    out = subprocess.run([str(TARGET), "--udp-layout"], capture_output=True, text=True, timeout=10,
                         check=True).stdout
    assert "| 0 | `magic` | u32 |" in out and "| 160 | `current` | f64 | 8 | A |" in out
    doc = (ROOT / "docs" / "lab-io.md").read_text()
    assert out.strip() in doc, "docs/lab-io.md: paste the output of `rths-target --udp-layout`"
