"""Results packs: a results database with its records, specs, recorded replies, report
and provenance in one file (make_pack), checked by replaying every episode offline on
another machine (verify_pack), and compared with others' packs (pack_boards)."""

from trajgen.packs.archive import PackError, read_pack, write_pack
from trajgen.packs.compare import ABS_TOLERANCE, REL_TOLERANCE, Divergence, first_divergence
from trajgen.packs.leaderboard import pack_boards
from trajgen.packs.make import PACK_SUFFIX, PackSummary, make_pack
from trajgen.packs.manifest import PackManifest
from trajgen.packs.verify import Replayed, Verification, open_pack, verify_pack

__all__ = [
    "ABS_TOLERANCE",
    "PACK_SUFFIX",
    "REL_TOLERANCE",
    "Divergence",
    "PackError",
    "PackManifest",
    "PackSummary",
    "Replayed",
    "Verification",
    "first_divergence",
    "make_pack",
    "open_pack",
    "pack_boards",
    "read_pack",
    "verify_pack",
    "write_pack",
]
