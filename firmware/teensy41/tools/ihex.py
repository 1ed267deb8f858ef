"""Intel HEX reading and writing (record types 00 data, 01 end of file, 02 extended segment
address, 04 extended linear address, 03/05 start address). Python standard library only."""


class HexError(ValueError):
    pass


def read(path):
    """{address: byte} of every data record; checks each record's length and checksum."""
    image, base, ended = {}, 0, False
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            if ended:
                raise HexError(f"{path}:{number}: record after the end-of-file record")
            if line[0] != ":" or len(line) < 11 or len(line) % 2 == 0:
                raise HexError(f"{path}:{number}: not an Intel HEX record")
            try:
                raw = bytes.fromhex(line[1:])
            except ValueError:
                raise HexError(f"{path}:{number}: not hexadecimal") from None
            count, address, kind = raw[0], int.from_bytes(raw[1:3], "big"), raw[3]
            if len(raw) != count + 5:
                raise HexError(f"{path}:{number}: length field {count} does not match")
            if sum(raw) & 0xFF:
                raise HexError(f"{path}:{number}: checksum error")
            payload = raw[4:4 + count]
            if kind == 0:
                for i, b in enumerate(payload):
                    a = base + address + i
                    if a in image:
                        raise HexError(f"{path}:{number}: address 0x{a:08x} given twice")
                    image[a] = b
            elif kind == 1:
                ended = True
            elif kind == 2:
                base = int.from_bytes(payload, "big") << 4
            elif kind == 4:
                base = int.from_bytes(payload, "big") << 16
            elif kind not in (3, 5):
                raise HexError(f"{path}:{number}: unknown record type {kind}")
    if not ended:
        raise HexError(f"{path}: no end-of-file record")
    return image


def _record(kind, address, payload):
    raw = bytes([len(payload), (address >> 8) & 0xFF, address & 0xFF, kind]) + bytes(payload)
    return ":" + (raw + bytes([(-sum(raw)) & 0xFF])).hex().upper()


def write(path, image):
    """Writes {address: byte} as data records of up to 16 bytes with extended linear addresses."""
    lines, upper, addresses = [], None, sorted(image)
    i = 0
    while i < len(addresses):
        start = addresses[i]
        run = [image[start]]
        while (i + len(run) < len(addresses) and len(run) < 16
               and addresses[i + len(run)] == start + len(run)
               and (start + len(run)) & 0xFFFF != 0):
            run.append(image[start + len(run)])
        if start >> 16 != upper:
            upper = start >> 16
            lines.append(_record(4, 0, upper.to_bytes(2, "big")))
        lines.append(_record(0, start & 0xFFFF, run))
        i += len(run)
    lines.append(_record(1, 0, b""))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
