"""A minimal reader of 32-bit little-endian ELF files (the Arm images of this directory):
sections, program headers, symbols, and the bytes at a load address. Python standard library only."""
import struct


class Section:
    def __init__(self, name, type_, flags, addr, offset, size):
        self.name, self.type, self.flags = name, type_, flags
        self.addr, self.offset, self.size = addr, offset, size
        self.lma = addr  # set by Elf from the program headers

    SHF_ALLOC = 0x2
    SHT_NOBITS = 8

    @property
    def alloc(self):
        return bool(self.flags & self.SHF_ALLOC)

    @property
    def has_bytes(self):  # occupies bytes in the file (and so in the flash image)
        return self.type != self.SHT_NOBITS and self.size > 0


class Elf:
    PT_LOAD = 1

    def __init__(self, path):
        with open(path, "rb") as f:
            self.data = bytearray(f.read())
        d = self.data
        if d[:4] != b"\x7fELF" or d[4] != 1 or d[5] != 1:
            raise ValueError(f"{path}: not a 32-bit little-endian ELF file")
        (_, _, _, _, phoff, shoff, _, _, phentsize, phnum, shentsize, shnum,
         shstrndx) = struct.unpack_from("<HHIIIIIHHHHHH", d, 16)
        self.segments = [struct.unpack_from("<IIIIIIII", d, phoff + i * phentsize)
                         for i in range(phnum)]  # type offset vaddr paddr filesz memsz flags align
        raw = [struct.unpack_from("<IIIIIIIIII", d, shoff + i * shentsize) for i in range(shnum)]
        strtab = raw[shstrndx]
        self.sections = []
        for (name, type_, flags, addr, offset, size, link, _, _, _) in raw:
            s = Section(self._str(strtab[4], name), type_, flags, addr, offset, size)
            s.link = link
            self.sections.append(s)
        for s in self.sections:
            s.lma = self._lma(s)
        self.symbols = self._symbols()

    def _str(self, table_offset, index):
        end = self.data.index(b"\0", table_offset + index)
        return self.data[table_offset + index:end].decode()

    def _lma(self, s):
        """The load address: the section's place in the PT_LOAD segment that holds its bytes."""
        for (type_, offset, vaddr, paddr, filesz, memsz, _, _) in self.segments:
            if type_ != self.PT_LOAD:
                continue
            if s.has_bytes:
                if offset <= s.offset and s.offset + s.size <= offset + filesz:
                    return paddr + (s.offset - offset)
            elif vaddr <= s.addr < vaddr + memsz:
                return paddr + (s.addr - vaddr)
        return s.addr

    def _symbols(self):
        symbols = {}
        for s in self.sections:
            if s.type != 2:  # SHT_SYMTAB
                continue
            strtab = self.sections[s.link]
            for i in range(s.size // 16):
                name, value, size, _, _, _ = struct.unpack_from("<IIIBBH", self.data, s.offset + i * 16)
                if name:
                    symbols.setdefault(self._str(strtab.offset, name), (value, size))
        return symbols

    def symbol(self, name):
        """The value of a symbol (Thumb functions have bit 0 set), or None."""
        entry = self.symbols.get(name)
        return entry[0] if entry else None

    def section(self, name):
        return next((s for s in self.sections if s.name == name), None)

    def flash_image(self):
        """{load address: byte} of every allocated section with file contents: what objcopy
        -O ihex writes and what the board's flash must hold."""
        image = {}
        for s in self.sections:
            if s.alloc and s.has_bytes:
                for i in range(s.size):
                    image[s.lma + i] = self.data[s.offset + i]
        return image

    def file_offset(self, lma):
        """The file offset of the byte loaded at lma (for corrupting a copy), or None."""
        for s in self.sections:
            if s.alloc and s.has_bytes and s.lma <= lma < s.lma + s.size:
                return s.offset + (lma - s.lma)
        return None

    def read(self, lma, n):
        """n bytes at load address lma, from the section holding them."""
        off = self.file_offset(lma)
        if off is None or self.file_offset(lma + n - 1) != off + n - 1:
            raise ValueError(f"no section holds 0x{lma:08x}..+{n}")
        return bytes(self.data[off:off + n])
