"""The runtime: pose-to-field selection for the machine's controller.

    rt = fieldc.runtime.load("out/thor")      # checks the folder against its certificate
    sel = rt.select([30.0, -60.0, -90.0, -40.0])
    sel.field, sel.activation, sel.outside    # field index or None (stop)

Also: the C export (export_c) and the LFErec monitor (monitor).
"""

from fieldc.runtime.activation import Activation
from fieldc.runtime.lookup import Runtime, Selection, load

__all__ = ["Activation", "Runtime", "Selection", "load"]
