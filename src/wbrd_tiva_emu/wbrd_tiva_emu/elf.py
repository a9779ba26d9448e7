"""ELF32 little-endian ARM images: the loadable segments at their load (physical)
addresses, as a flasher writes them, and the symbol table (for tests that look up a
function or a variable by name). Only what a statically linked firmware image has: no
relocations, no dynamic section. Reference: the System V ABI ELF format (ELF32 header,
program headers PT_LOAD, section headers SHT_SYMTAB)."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Tuple, Union

PT_LOAD = 1
SHT_SYMTAB = 2
EM_ARM = 40


@dataclass(frozen=True)
class Image:
    segments: List[Tuple[int, bytes]]  # (load address, file bytes); .bss is not in the file
    symbols: Dict[str, int]  # name -> value (Thumb functions have bit 0 set)
    entry: int

    def symbol(self, name: str) -> int:
        """The address of ``name`` (bit 0, the Thumb bit, cleared)."""
        return self.symbols[name] & ~1


def load(path: Union[str, Path]) -> Image:
    data = Path(path).read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 1 or data[5] != 1:
        raise ValueError(f"{path}: not a 32-bit little-endian ELF")
    (e_type, e_machine, _, e_entry, e_phoff, e_shoff, _, _, e_phentsize, e_phnum, e_shentsize, e_shnum, _) = (
        struct.unpack_from("<HHIIIIIHHHHHH", data, 16)
    )
    if e_machine != EM_ARM:
        raise ValueError(f"{path}: not an ARM image (e_machine {e_machine})")
    segments = []
    for i in range(e_phnum):
        p_type, p_offset, _, p_paddr, p_filesz, _, _, _ = struct.unpack_from(
            "<IIIIIIII", data, e_phoff + i * e_phentsize
        )
        if p_type == PT_LOAD and p_filesz:
            segments.append((p_paddr, data[p_offset : p_offset + p_filesz]))
    symbols: Dict[str, int] = {}
    sections = [struct.unpack_from("<IIIIIIIIII", data, e_shoff + i * e_shentsize) for i in range(e_shnum)]
    for sh in sections:
        if sh[1] != SHT_SYMTAB:
            continue
        strtab = sections[sh[6]]
        for off in range(sh[4], sh[4] + sh[5], 16):
            st_name, st_value, _, _, _, st_shndx = struct.unpack_from("<IIIBBH", data, off)
            if st_name and st_shndx:
                start = strtab[4] + st_name
                name = data[start : data.index(b"\0", start)].decode()
                symbols.setdefault(name, st_value)
    return Image(segments, symbols, e_entry)
