"""The object-category vocabulary: names, synonyms, and the seen/unseen split of categories.

Category ids are 1-based positions in ``VOCABULARY`` (0 is background); they are stable because the
tuple is only ever appended to. In MJCF names a category appears as its ``key`` (spaces become
underscores): ``kitchen counter`` -> ``kitchen_counter``.

Splits of episodes (HM3D-OVON style) use the categories like this:
``train`` and ``val_seen`` -> seen categories by name; ``val_seen_synonyms`` -> seen categories by a
synonym; ``val_unseen`` -> the held-out (unseen) categories, never trained on.
"""

from dataclasses import dataclass

SEEN = "seen"
UNSEEN = "unseen"


@dataclass(frozen=True)
class Category:
    """One object category."""

    name: str
    """Display and goal text, lower case, words separated by single spaces."""
    synonyms: tuple[str, ...]
    """Other goal texts meaning the same category (used by the val_seen_synonyms split)."""
    split: str
    """``seen`` (train categories) or ``unseen`` (held out for val_unseen)."""

    @property
    def key(self) -> str:
        """The name as it appears in MJCF object names: spaces become underscores."""
        return self.name.replace(" ", "_")


def _c(name: str, *synonyms: str, split: str = SEEN) -> Category:
    return Category(name, tuple(synonyms), split)


VOCABULARY: tuple[Category, ...] = (
    _c("chair", "seat", "dining chair"),
    _c("sofa", "couch", "settee"),
    _c("bed", "double bed"),
    _c("table", "dining table"),
    _c("toilet", "wc", "toilet bowl"),
    _c("tv", "television", "tv monitor"),
    _c("plant", "potted plant", "houseplant"),
    _c("sink", "basin", "washbasin"),
    _c("kitchen counter", "countertop", "kitchen worktop"),
    _c("cabinet", "cupboard"),
    _c("mirror", "looking glass"),
    _c("box", "carton", "cardboard box"),
    _c("clothes", "clothing", "garment"),
    _c("bathtub", "tub", "bath"),
    _c("shower", "shower stall"),
    _c("refrigerator", "fridge"),
    _c("oven", "stove", "cooker"),
    _c("microwave", "microwave oven"),
    _c("washing machine", "washer"),
    _c("dresser", "chest of drawers"),
    _c("nightstand", "bedside table", "night table"),
    _c("desk", "writing desk"),
    _c("bookshelf", "bookcase"),
    _c("lamp", "floor lamp"),
    _c("armchair", "easy chair", "lounge chair"),
    _c("stool", "bar stool"),
    _c("bench", "long seat"),
    _c("trash can", "bin", "garbage can", "wastebasket"),
    _c("towel", "bath towel"),
    _c("pillow", "cushion"),
    _c("picture", "painting", "framed picture"),
    _c("rug", "carpet", "mat"),
    _c("fireplace", "hearth"),
    _c("piano", "upright piano"),
    _c("laptop", "notebook computer"),
    _c("backpack", "rucksack"),
    _c("vase", "flower vase", split=UNSEEN),
    _c("suitcase", "luggage", split=UNSEEN),
    _c("basket", "wicker basket", split=UNSEEN),
    _c("fan", "electric fan", split=UNSEEN),
    _c("printer", "laser printer", split=UNSEEN),
    _c("bucket", "pail", split=UNSEEN),
    _c("globe", "world globe", split=UNSEEN),
    _c("guitar", "acoustic guitar", split=UNSEEN),
    _c("teddy bear", "stuffed bear", split=UNSEEN),
    _c("kettle", "electric kettle", split=UNSEEN),
    _c("radiator", "heater", split=UNSEEN),
    _c("shoe rack", "shoe shelf", split=UNSEEN),
)

_BY_KEY = {c.key: c for c in VOCABULARY}
_BY_TEXT = {text: c for c in VOCABULARY for text in (c.name, *c.synonyms)}


def category_id(category: Category) -> int:
    """The 1-based id of ``category`` (0 is background)."""
    return VOCABULARY.index(category) + 1


def by_id(category_id_: int) -> Category:
    """The category with 1-based id ``category_id_``."""
    if not 1 <= category_id_ <= len(VOCABULARY):
        raise KeyError(f"category id {category_id_} is outside 1..{len(VOCABULARY)}")
    return VOCABULARY[category_id_ - 1]


def by_key(key: str) -> Category | None:
    """The category whose MJCF key (``kitchen_counter``) or name is ``key``, else None."""
    return _BY_KEY.get(key.replace(" ", "_").lower())


def categories(split: str) -> tuple[Category, ...]:
    """All categories of ``split`` (``seen`` or ``unseen``)."""
    if split not in (SEEN, UNSEEN):
        raise ValueError(f"split must be '{SEEN}' or '{UNSEEN}', not {split!r}")
    return tuple(c for c in VOCABULARY if c.split == split)


def normalise(text: str) -> str:
    """Lower case, underscores and repeated blanks folded to single spaces."""
    return " ".join(text.replace("_", " ").lower().split())


def resolve(text: str) -> Category | None:
    """The category a free-text goal names, or None.

    An exact name or synonym wins; otherwise the longest name or synonym that ends the text
    (``"white box"`` -> box, ``"the big potted plant"`` -> plant).
    """
    goal = normalise(text)
    if goal in _BY_TEXT:
        return _BY_TEXT[goal]
    words = goal.split()
    for start in range(1, len(words)):
        tail = " ".join(words[start:])
        if tail in _BY_TEXT:
            return _BY_TEXT[tail]
    return None
