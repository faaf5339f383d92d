"""Hardware drivers: Pelco-D codec and serial transport, device emulator, ONVIF PTZ backend and
fake camera, pelco_driver_node and onvif_driver_node (see README.md)."""
