"""psvf.runtime — the distributed runtime: launching the processes (``psvf launch``), watching
the bus (``psvf spy``), recording it (``psvf record``) and reading its logs.

The message types are the generated package ``psvf_lcm``; see docs/runtime.md.
"""
