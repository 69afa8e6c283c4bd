"""Tests of scripts/check_layers.py: on the real tree it passes; on small trees it finds an
include pointing up a layer, a circular LAYERS list, and a source missing from SOURCES."""
import contextlib
import io
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(REPO, "scripts"))

import check_layers  # noqa: E402


def write(root, path, text):
    full = os.path.join(root, path)
    os.makedirs(os.path.dirname(full), exist_ok=True)
    with open(full, "w") as f:
        f.write(text)


def tiny_tree(root, low_layers="", high_layers="low", low_include="", extra_source=""):
    """Two layers, low < high; each has one .cpp listed in SOURCES."""
    write(root, "renderer/CMakeLists.txt",
          "foreach(layer low high)\n  add_subdirectory(src/${layer})\nendforeach()\n")
    write(root, "renderer/src/low/CMakeLists.txt",
          f"relief_layer(low\n  SOURCES a.cpp {extra_source}\n  LAYERS {low_layers})\n")
    write(root, "renderer/src/high/CMakeLists.txt",
          f"relief_layer(high\n  SOURCES b.cpp\n  LAYERS {high_layers})\n")
    write(root, "renderer/src/low/a.cpp", f'#include "low/a.h"\n{low_include}\n')
    write(root, "renderer/src/low/a.h", "#pragma once\n")
    write(root, "renderer/src/high/b.cpp", '#include "low/a.h"\n#include "high/b.h"\n')
    write(root, "renderer/src/high/b.h", "#pragma once\n")


def problems(root):
    return check_layers.check(root)[2]


class CheckLayers(unittest.TestCase):
    def test_the_real_tree_has_no_upward_dependency(self):
        with contextlib.redirect_stdout(io.StringIO()) as out:
            status = check_layers.main([REPO])
        self.assertEqual(status, 0, out.getvalue())

    def test_a_layered_tree_passes(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root)
            self.assertEqual(problems(root), [])

    def test_an_include_pointing_up_is_found(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root, low_include='#include "high/b.h"')
            found = problems(root)
            self.assertEqual(len(found), 1, found)
            self.assertIn("renderer/src/low/a.cpp:2: includes high/", found[0])

    def test_a_circular_layer_list_is_found(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root, low_layers="high")
            found = problems(root)
            self.assertTrue(any("low uses high, which is not a layer below it" in p
                                for p in found), found)

    def test_a_source_left_out_of_the_list_is_found(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root)
            write(root, "renderer/src/low/c.cpp", "\n")
            found = problems(root)
            self.assertEqual(len(found), 1, found)
            self.assertIn("c.cpp is in the folder but not in SOURCES", found[0])

    def test_an_include_of_a_layer_not_declared_is_found(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root, high_layers="")
            found = problems(root)
            self.assertEqual(len(found), 1, found)
            self.assertIn("renderer/src/high/b.cpp:1: includes low/", found[0])

    def test_a_source_tree_path_is_found(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root, low_include='const char* kDir = RELIEF_SOURCE_DIR;')
            found = problems(root)
            self.assertEqual(len(found), 1, found)
            self.assertIn("renderer/src/low/a.cpp:2: names RELIEF_SOURCE_DIR", found[0])

    def test_the_graph_prints_as_dot(self):
        with tempfile.TemporaryDirectory() as root:
            tiny_tree(root)
            order, declared, _ = check_layers.check(root)
            self.assertIn("high -> low;", check_layers.dot(order, declared))


if __name__ == "__main__":
    unittest.main()
