"""`fieldc export`: a proved build's fields as polygons for a safety scanner's own tool.

polygon   sector fan -> closed polygon that contains every beam's wedge sector
frame     the scanner frame every format states
os32c     OMRON OS32C Configuration Tool zone files (.txt)
dxf       one layer per field, closed LWPOLYLINE (ezdxf)
table     CSV: vertices and the per-beam table
svg       drawings at a known scale for Safety Designer's background scaling
cases     the monitoring-case table (CSV)
manifest  sha256 of every exported file and of the build's certificate
run       the export as one call; commands: the click command
"""
