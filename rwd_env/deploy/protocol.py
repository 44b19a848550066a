"""Dynamixel Protocol 2.0 framing: CRC-16, byte stuffing, packet build and parse.

Used by the emulated motors; the runner talks through the unmodified ``dynamixel-sdk``.
"""

from __future__ import annotations

HEADER = bytes([0xFF, 0xFF, 0xFD, 0x00])
BROADCAST_ID = 0xFE
PING, READ, WRITE, REBOOT, SYNC_READ, SYNC_WRITE, STATUS = 0x01, 0x02, 0x03, 0x08, 0x82, 0x83, 0x55
# status error numbers (low 7 bits of the error byte)
ERR_RESULT_FAIL, ERR_INSTRUCTION, ERR_CRC, ERR_DATA_RANGE = 1, 2, 3, 4
ERR_DATA_LENGTH, ERR_DATA_LIMIT, ERR_ACCESS = 5, 6, 7


def _crc_table() -> list[int]:
    table = []
    for i in range(256):
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x8005) if c & 0x8000 else c << 1
        table.append(c & 0xFFFF)
    return table


_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16 of Protocol 2.0: polynomial 0x8005, initial 0, not reflected."""
    crc = 0
    for b in data:
        crc = ((crc << 8) ^ _TABLE[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert 0xFD after every FF FF FD in instruction/params (byte stuffing)."""
    out = bytearray()
    for b in body:
        out.append(b)
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Remove the stuffing byte after every FF FF FD."""
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd" and i + 1 < len(body) \
                and body[i + 1] == 0xFD:
            i += 1
        i += 1
    return bytes(out)


def build_packet(dxl_id: int, instruction: int, params: bytes = b"") -> bytes:
    """A complete packet: header, id, length, instruction, stuffed params, CRC."""
    body = stuff(bytes([instruction]) + params)
    length = len(body) + 2
    pkt = HEADER + bytes([dxl_id, length & 0xFF, length >> 8]) + body
    c = crc16(pkt)
    return pkt + bytes([c & 0xFF, c >> 8])


def build_status(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    """A status packet (instruction 0x55, then the error byte)."""
    return build_packet(dxl_id, STATUS, bytes([error]) + params)


class PacketError(ValueError):
    """A malformed or CRC-failing packet."""


def parse_packet(pkt: bytes) -> tuple[int, int, bytes]:
    """(id, instruction, unstuffed params) of one complete packet; PacketError if bad."""
    if len(pkt) < 10 or pkt[:4] != HEADER:
        raise PacketError(f"bad header or short packet: {pkt.hex()}")
    length = pkt[5] | (pkt[6] << 8)
    if len(pkt) != 7 + length:
        raise PacketError(f"length field {length} does not match packet size {len(pkt)}")
    if crc16(pkt[:-2]) != (pkt[-2] | (pkt[-1] << 8)):
        raise PacketError("CRC mismatch")
    body = unstuff(pkt[7:-2])
    return pkt[4], body[0], body[1:]


def split_stream(buf: bytearray) -> list[bytes]:
    """Pop every complete packet from the front of ``buf`` (resyncing on the header)."""
    out = []
    while True:
        i = buf.find(HEADER)
        if i < 0:
            del buf[: max(0, len(buf) - 3)]
            return out
        if i:
            del buf[:i]
        if len(buf) < 7:
            return out
        n = 7 + (buf[5] | (buf[6] << 8))
        if len(buf) < n:
            return out
        out.append(bytes(buf[:n]))
        del buf[:n]
