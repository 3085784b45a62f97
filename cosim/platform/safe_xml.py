"""XML from others (FMU model descriptions, SSP system structures) parsed at a bounded cost.

Before a tree is built: the text may not be larger than the size limit and may not declare a DOCTYPE (FMI and
SSP files have none; entities could read files or expand a few bytes into gigabytes). While parsing: no DTD, no
entity, no network, lxml's own limits on one text node (huge_tree=False), at most the element limit of elements
and at most MAX_DEPTH levels. The cost of what comes after (fmpy builds about 3 kB of Python objects per
variable) is bounded by the element count.

Limits (defaults below) are raised by environment variables:

    PHD_COSIM_XML_MAX_MB        size of one XML file [MB = 10**6 bytes]   (default 100)
    PHD_COSIM_XML_MAX_ELEMENTS  elements of one XML file                (default 1000000)
"""
from __future__ import annotations

import io
import os
from dataclasses import dataclass

from lxml import etree

from cosim.platform.number_text import integer_from_text, number_from_text

_DOCTYPE = ("{where}: declares a DOCTYPE (an entity could read other files or expand without bound); FMI and "
            "SSP files have none, so it is refused")
MAX_DEPTH = 64  # levels of nested elements; a model description has about 6, an SSD about 10


class XmlError(ValueError):
    """An XML text is refused (too large, too many elements, too deep, a DOCTYPE, not well-formed); the message
    names the file and the limit."""


@dataclass(frozen=True)
class XmlLimits:
    """What one XML text may cost; `from_environment()` reads the PHD_COSIM_XML_* variables."""

    max_bytes: int = 100 * 10 ** 6
    max_elements: int = 1_000_000

    @classmethod
    def from_environment(cls) -> "XmlLimits":
        values = {}
        for field, variable in (("max_bytes", "PHD_COSIM_XML_MAX_MB"), ("max_elements", "PHD_COSIM_XML_MAX_ELEMENTS")):
            text = os.environ.get(variable)
            if text is None or not text.strip():
                continue
            try:
                number = number_from_text(text) if field == "max_bytes" else integer_from_text(text)
            except ValueError:
                number = -1
            if not number > 0:
                raise XmlError(f"environment variable {variable}={text!r}: expected a positive "
                               f"{'number' if field == 'max_bytes' else 'integer'}")
            values[field] = int(number * 10 ** 6) if field == "max_bytes" else number
        return cls(**values)


def _hint(variable: str) -> str:
    return f"set {variable} to raise the limit if you trust this file"


def check_xml_size(size: int, where: str, limits: XmlLimits | None = None) -> None:
    """Refuse an XML text of `size` bytes before it is read, when it is over the size limit."""
    limits = limits or XmlLimits.from_environment()
    if size > limits.max_bytes:
        raise XmlError(f"{where}: {size / 10 ** 6:.1f} MB of XML, more than the limit of "
                       f"{limits.max_bytes / 10 ** 6:.1f} MB ({_hint('PHD_COSIM_XML_MAX_MB')})")


# the parser of every XML text from others, once check_xml has passed it
_PARSER = etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True, huge_tree=False)


class _Prolog(io.RawIOBase):
    """A binary stream that keeps its first PROLOG bytes, to say "DOCTYPE" when the parser stops in one."""

    PROLOG = 1 << 16

    def __init__(self, stream):
        self.stream, self.start = stream, b""

    def readable(self) -> bool:
        return True

    def read(self, size=-1) -> bytes:
        chunk = self.stream.read(size)
        if len(self.start) < self.PROLOG:
            self.start += chunk[:self.PROLOG - len(self.start)]
        return chunk


def check_xml(data, where: str, limits: XmlLimits | None = None) -> None:
    """Refuse the XML text `data` (bytes, or a binary stream such as an archive member: then it is never held
    whole) unless it is well-formed and within the limits; finished elements are dropped as the parse goes, so the
    check holds one path of the tree, not the tree (named `where` in messages)."""
    limits = limits or XmlLimits.from_environment()
    if isinstance(data, (bytes, bytearray)):
        check_xml_size(len(data), where, limits)
        data = io.BytesIO(data)
    source = _Prolog(data)
    events = etree.iterparse(source, events=("start", "end"), resolve_entities=False, load_dtd=False,
                             no_network=True, huge_tree=False, remove_comments=True, remove_pis=True)
    count = depth = 0
    root = None
    try:
        for event, element in events:
            if event == "end":
                depth -= 1
                element.clear(keep_tail=False)
                while element.getprevious() is not None:
                    del element.getparent()[0]
                continue
            if root is None:
                root = element
                if element.getroottree().docinfo.doctype:
                    raise XmlError(_DOCTYPE.format(where=where))
            count += 1
            depth += 1
            if count > limits.max_elements:
                raise XmlError(f"{where}: more than {limits.max_elements} XML elements, the limit "
                               f"({_hint('PHD_COSIM_XML_MAX_ELEMENTS')})")
            if depth > MAX_DEPTH:
                raise XmlError(f"{where}: XML elements nested more than {MAX_DEPTH} levels deep (line "
                               f"{element.sourceline}); FMI and SSP files need fewer than 20")
    except etree.XMLSyntaxError as error:
        if b"<!DOCTYPE" in source.start:  # an entity stopped the parser before the root element was reported
            raise XmlError(_DOCTYPE.format(where=where)) from None
        raise XmlError(f"{where} is not well-formed XML: {' '.join(str(error).split())}") from None
    if root is None:
        raise XmlError(f"{where}: is empty")


def parse_xml(data: bytes, where: str, limits: XmlLimits | None = None) -> etree._Element:
    """The root element of the XML text `data` (named `where` in messages), after check_xml."""
    check_xml(data, where, limits)
    return etree.fromstring(data, _PARSER)


def parse_xml_file(path, where: str | None = None, limits: XmlLimits | None = None) -> etree._Element:
    """parse_xml on the file at `path`, its size checked before it is read."""
    where = where or str(path)
    limits = limits or XmlLimits.from_environment()
    with open(path, "rb") as f:
        check_xml_size(os.fstat(f.fileno()).st_size, where, limits)
        return parse_xml(f.read(limits.max_bytes + 1), where, limits)


__all__ = ["MAX_DEPTH", "XmlError", "XmlLimits", "check_xml", "check_xml_size", "parse_xml", "parse_xml_file"]
