# LCM message types (package psvf_lcm): generated for C++, Python and Java.
