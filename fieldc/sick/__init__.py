"""Scanner I/O for SICK LMS/TiM devices: field variables (fieldvar), CoLa framing (cola,
values), login hash (login), a build's upload telegrams and fields.cola (telegrams), the
pyserial client (transport), the upload procedure with backup and restore (upload, backup),
the LFErec field-evaluation record (lferec), and an emulator (device, evaluation, emulator,
infringe). The click commands live in commands.
"""
