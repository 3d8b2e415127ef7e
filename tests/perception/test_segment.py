import math

import pytest

from trajgen.perception import Camera, SimSegmenter, detect, parse_query
from trajgen.perception.labels import MAX_QUERY_CHARS, singular
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera
from trajgen.sim.types import Frame

from .scenes import label

LABELS = {
    "can_1": label(1, "can_1", "can", synonyms=("soda can", "tin"), colour="red"),
    "can_2": label(2, "can_2", "can", synonyms=("soda can", "tin"), colour="blue"),
    "can_3": label(3, "can_3", "can", synonyms=("soda can", "tin"), colour="red"),
    "mustard": label(4, "mustard_bottle_1", "mustard bottle", colour="yellow"),
    "apple": label(5, "apple_1", "apple", synonyms=("fruit",), colour="red"),
    "bowl": label(6, "bowl_1", "bowl", colour="white"),
    "bowl rim": label(7, "bowl_1", "bowl", part="rim", colour="white"),
    "pan": label(8, "pan_1", "frying pan", synonyms=("pan", "skillet"), colour="black"),
    "pan handle": label(9, "pan_1", "frying pan", part="handle", colour="black"),
}


def _scene() -> Frame:
    info = top_down_camera(320, 240, eye=(0.0, 0.5, 1.1))
    L = LABELS
    shapes = [
        Cylinder(L["can_1"], 0.15, 0.60, 0.033, 0.12),
        Cylinder(L["can_2"], -0.20, 0.40, 0.033, 0.12),
        Cylinder(L["can_3"], 0.00, 0.65, 0.033, 0.12),
        Cuboid(L["mustard"], -0.05, 0.45, 0.4, 0.09, 0.06, 0.19),
        Cylinder(L["apple"], 0.25, 0.40, 0.04, 0.08),
        Cylinder(L["bowl rim"], -0.25, 0.65, 0.08, 0.06),
        Cylinder(L["bowl"], -0.25, 0.65, 0.07, 0.061),
        Cuboid(L["pan"], 0.10, 0.30, 0.0, 0.20, 0.20, 0.04),
        Cuboid(L["pan handle"], 0.27, 0.30, 0.0, 0.14, 0.03, 0.04),
    ]
    return render(info, shapes)


FRAME = _scene()


def _objects(query: str) -> list[tuple[str, str]]:
    return [(d.name, d.object_name) for d in SimSegmenter().segment(FRAME, query)]


def _names(query: str) -> list[str]:
    return [d.object_name for d in SimSegmenter().segment(FRAME, query)]


def test_singular_forms() -> None:
    pairs = {
        "cans": "can",
        "boxes": "box",
        "berries": "berry",
        "glasses": "glass",
        "knives": "knife",
        "dishes": "dish",
        "tomatoes": "tomato",
        "bus": "bus",
    }
    for plural, one in pairs.items():
        assert singular(plural) == one


def test_every_instance_is_returned_left_to_right() -> None:
    assert _objects("cans") == [("can 1", "can_2"), ("can 2", "can_3"), ("can 3", "can_1")]
    assert _objects("can") == _objects("the cans")
    assert _names("all the soda cans") == _names("tins") == ["can_2", "can_3", "can_1"]
    assert [d.name for d in SimSegmenter().segment(FRAME, "soda cans")] == [
        "soda can 1",
        "soda can 2",
        "soda can 3",
    ]


def test_articles_case_colours_and_word_order() -> None:
    assert _objects("mustard bottle") == [("mustard bottle", "mustard_bottle_1")]
    assert _objects("The Mustard Bottle.") == _objects("bottle mustard")
    assert _objects("mustard") == [("mustard", "mustard_bottle_1")]
    assert _objects("the yellow mustard bottle") == [("yellow mustard bottle", "mustard_bottle_1")]
    assert _objects("the red apple") == [("red apple", "apple_1")]
    assert _objects("red cans") == [("red can 1", "can_3"), ("red can 2", "can_1")]
    assert _objects("blue can") == [("blue can", "can_2")]
    assert _names("the leftmost can") == _names("cans")


def test_parts_in_every_phrasing() -> None:
    rim = [("bowl rim", "bowl_1")]
    assert _objects("rim of the bowl") == rim
    assert _objects("the bowl's rim") == rim
    assert _objects("bowl rim") == rim
    assert _objects("handle of the pan") == [("pan handle", "pan_1")]
    handle = SimSegmenter().segment(FRAME, "the pan's handle")
    assert [d.part for d in handle] == ["handle"] and handle[0].seg_ids == (9,)
    whole = SimSegmenter().segment(FRAME, "frying pan")
    assert whole[0].seg_ids == (8, 9)
    assert int(whole[0].mask.sum()) > int(handle[0].mask.sum())


def test_negatives() -> None:
    assert _objects("banana") == []
    assert _objects("green apple") == []
    assert _objects("handle of the bowl") == []
    assert _objects("rim of the can") == []


EVERY_OBJECT = {
    "can_1", "can_2", "can_3", "mustard_bottle_1", "apple_1", "bowl_1", "pan_1"
}  # fmt: skip


@pytest.mark.parametrize(
    "query", ["object", "objects", "all objects", "everything", "items", "things", "all items",
              "every object", "the objects on the table", "everything in the scene", "stuff"],
)  # fmt: skip
def test_a_generic_query_returns_every_whole_object(query: str) -> None:
    found = SimSegmenter().segment(FRAME, query)
    assert {d.object_name for d in found} == EVERY_OBJECT
    assert [d.name for d in found] == [f"object {i}" for i in range(1, 8)]
    assert all(d.part is None for d in found)
    assert parse_query(query).generic


def test_a_generic_query_keeps_its_colour() -> None:
    assert sorted(_names("red objects")) == ["apple_1", "can_1", "can_3"]
    assert {d.name for d in SimSegmenter().segment(FRAME, "red objects")} == {
        "red object 1", "red object 2", "red object 3"
    }  # fmt: skip


def test_specific_queries_are_not_generic() -> None:
    for q in ("cans", "all cans", "the object next to the bowl", "red apple"):
        assert not parse_query(q).generic, q


def test_a_part_word_alone_names_that_part_of_whichever_object_has_it() -> None:
    assert _objects("handle") == [("handle", "pan_1")]
    [rim] = SimSegmenter().segment(FRAME, "rim")
    assert FRAME.segmentation is not None
    assert set(FRAME.segmentation[rim.mask].tolist()) == {7}
    assert _objects("the rims") == [("rim", "bowl_1")]


def test_a_query_naming_nothing_is_an_error() -> None:
    with pytest.raises(ValueError, match="names nothing"):
        parse_query("the")


def test_part_query_masks_only_the_part() -> None:
    [rim] = SimSegmenter().segment(FRAME, "rim of the bowl")
    assert FRAME.segmentation is not None
    assert set(FRAME.segmentation[rim.mask].tolist()) == {7}


def test_detect_boxes_follow_the_instances() -> None:
    res = detect(FRAME, "cans")
    xs = [b.center[0] for b in res.boxes if b is not None]
    assert xs == sorted(xs) and len(xs) == 3
    assert [round(x, 2) for x in xs] == [-0.2, 0.0, 0.15]
    cam = Camera.from_info(FRAME.camera)
    assert all(b is not None and b.round for b in res.boxes)
    assert cam.width == 320 and math.isfinite(xs[0])


def test_a_query_is_read_with_its_whitespace_runs_as_one_space() -> None:
    spaced = parse_query("  the   rim \n of\tthe    bowl  ", ["rim"])
    assert (spaced.objects, spaced.part) == (parse_query("rim of the bowl", ["rim"]).objects, "rim")
    wide, plain = parse_query("red" + " " * 250 + "can"), parse_query("red can")
    assert (wide.colours, wide.objects) == (plain.colours, plain.objects) == (("red",), ("can",))


def test_a_query_over_the_limit_is_refused_naming_it() -> None:
    with pytest.raises(ValueError, match=f"may have at most {MAX_QUERY_CHARS}"):
        parse_query("a" + " " * 120_000 + "b")
