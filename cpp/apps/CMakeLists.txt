# Control binaries: psvf-hal, psvf-wam-control, psvf-fixture.
