"""Read a run recording back, also when the process that wrote it was killed.

The file is read as a stream of records: every complete chunk (its CRC checked) yields its messages;
at the first truncated or corrupt record reading stops and ``Recording.truncated`` says where.
Protobuf messages are decoded with their embedded schemas, JSON channels to dicts.
"""

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_protobuf.decoder import DecoderFactory

from ovnav.errors import UserError


@dataclass(frozen=True)
class RecordedMessage:
    topic: str
    log_time_ns: int
    message: Any
    """A protobuf message (Foxglove schema) or a dict (JSON channel)."""


@dataclass
class Recording:
    path: Path
    messages: list[RecordedMessage] = field(default_factory=list)
    chunks: int = 0
    """Complete chunks read."""
    complete: bool = False
    """The footer was reached (the writer closed the file)."""
    truncated_reason: str = ""

    @property
    def truncated(self) -> bool:
        return not self.complete

    def topic(self, name: str) -> list[RecordedMessage]:
        return [m for m in self.messages if m.topic == name]

    def summary(self) -> dict[str, Any]:
        counts: dict[str, int] = {}
        for m in self.messages:
            counts[m.topic] = counts.get(m.topic, 0) + 1
        return {"path": str(self.path), "messages": len(self.messages), "chunks": self.chunks,
                "complete": self.complete, "truncated_reason": self.truncated_reason, "topics": counts}


def _decode_all(records: Iterator, schemas: dict, channels: dict, decoders: dict, out: list) -> None:
    for record in records:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels[record.channel_id]
            if channel.message_encoding == "json":
                message = json.loads(record.data)
            else:
                if channel.id not in decoders:
                    decoders[channel.id] = DecoderFactory().decoder_for(channel.message_encoding,
                                                                        schemas[channel.schema_id])
                message = decoders[channel.id](record.data)
            out.append(RecordedMessage(channel.topic, record.log_time, message))


def read_recording(path: str | Path) -> Recording:
    """All messages up to the last complete chunk, in file order (which is time order for our writer)."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"recording {path} not found")
    rec = Recording(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Any] = {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, emit_chunks=True, validate_crcs=False).records:
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    chunk_messages: list[RecordedMessage] = []
                    _decode_all(iter(inner), schemas, channels, decoders, chunk_messages)
                    rec.messages += chunk_messages
                    rec.chunks += 1
                elif isinstance(record, Footer):
                    rec.complete = True
                elif not isinstance(record, DataEnd):
                    _decode_all(iter([record]), schemas, channels, decoders, rec.messages)
        except Exception as err:  # noqa: BLE001 - any damage ends the readable part, never the reader
            rec.truncated_reason = f"{type(err).__name__}: {err}" or type(err).__name__
    if not rec.complete and not rec.truncated_reason:
        rec.truncated_reason = "no footer (the writer did not close the file)"
    if rec.chunks == 0 and not rec.messages and rec.truncated_reason.startswith("InvalidMagic"):
        raise UserError(f"{path} is not an MCAP file ({rec.truncated_reason})")
    return rec
