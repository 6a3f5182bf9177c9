"""rths.link -- the host side of the LCM wire to rths-target.

    from rths.link import Target
    with Target("udpm://239.255.76.67:7667?ttl=0") as t:
        up = t.upload(blob)          # chunks, CRC, per-chunk ack, retry
        t.load(); t.arm_and_start()     # START retried until the arm ramp is done
        rec = t.record()             # until DONE/HOLD/ABORTED; rec.lost == 0 proves completeness
        st = t.status()              # newest heartbeat, TargetTimeout if none within 1 s

See docs/target-pc.md for the messages, channels and status figures.
"""
from .client import (  # noqa: F401
    CHANNELS, CH_CHANNELS, COMMANDS, Batch, ChannelTable, DEFAULT_URL, STATES, Ack, CommandError, Fault, LinkError, Recording,
    SchemaMismatch, Status, Target, TargetTimeout, UploadError, UploadResult, telemetry_channels,
)
