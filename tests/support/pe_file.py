"""Read a Windows PE file's headers, export names and imported DLLs (PE/COFF specification), for tests of the
win64 binaries: no Windows tool needed."""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

MACHINE_AMD64 = 0x8664
IMAGE_FILE_DLL = 0x2000
PE32_PLUS = 0x20B


@dataclass(frozen=True)
class PeFile:
    machine: int
    characteristics: int
    magic: int
    exports: tuple[str, ...]
    imports: tuple[str, ...]

    @property
    def is_pe32_plus_x86_64_dll(self) -> bool:
        return self.machine == MACHINE_AMD64 and self.magic == PE32_PLUS and bool(self.characteristics & IMAGE_FILE_DLL)


def read_pe(path) -> PeFile:
    data = Path(path).read_bytes()
    if data[:2] != b"MZ":
        raise ValueError(f"{path}: no DOS header")
    pe = struct.unpack_from("<I", data, 0x3C)[0]
    if data[pe:pe + 4] != b"PE\0\0":
        raise ValueError(f"{path}: no PE signature")
    machine, sections, _, _, _, optional_size, characteristics = struct.unpack_from("<HHIIIHH", data, pe + 4)
    optional = pe + 24
    magic = struct.unpack_from("<H", data, optional)[0]
    directories = optional + (112 if magic == PE32_PLUS else 96)
    table = optional + optional_size
    spans = [struct.unpack_from("<IIII", data, table + 40 * i + 8) for i in range(sections)]

    def offset(rva: int) -> int:
        for virtual_size, address, raw_size, raw_pointer in spans:
            if address <= rva < address + max(virtual_size, raw_size):
                return rva - address + raw_pointer
        raise ValueError(f"{path}: RVA {rva:#x} is in no section")

    def c_string(rva: int) -> str:
        start = offset(rva)
        return data[start:data.index(b"\0", start)].decode("ascii")

    export_rva, export_size = struct.unpack_from("<II", data, directories)
    exports = []
    if export_size:
        count, names = struct.unpack_from("<II", data, offset(export_rva) + 24)[0], \
            struct.unpack_from("<I", data, offset(export_rva) + 32)[0]
        exports = [c_string(struct.unpack_from("<I", data, offset(names) + 4 * i)[0]) for i in range(count)]
    import_rva, import_size = struct.unpack_from("<II", data, directories + 8)
    imports = []
    if import_size:
        at = offset(import_rva)
        while True:
            descriptor = struct.unpack_from("<IIIII", data, at)
            if not any(descriptor):
                break
            imports.append(c_string(descriptor[3]))
            at += 20
    return PeFile(machine, characteristics, magic, tuple(exports), tuple(imports))
