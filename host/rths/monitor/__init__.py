"""The control room: `rths monitor` (live web page, viewers and one operator), `rths spy`
(lcm-spy with the RTHS types), `rths replay` (a log replayed without re-arming)."""
