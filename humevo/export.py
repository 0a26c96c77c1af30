"""Writing meshes (GLB, OBJ, STL, PLY via trimesh) and genomes (JSON)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from . import jsonio, limits
from .atomic import write_bytes_atomic
from .genes import GENE_NAMES, as_genome, genome_from_mapping
from .limits import quote
from .mesher import Mesh

#: File suffixes :func:`export_mesh` writes, and trimesh's name for each.
MESH_FORMATS = {".glb": "glb", ".obj": "obj", ".stl": "stl", ".ply": "ply"}


def mesh_format(path) -> str:
    """trimesh file type for ``path``'s suffix; ValueError for any other suffix."""
    suffix = Path(path).suffix.lower()
    if suffix not in MESH_FORMATS:
        raise ValueError(
            f"path must end in one of {', '.join(MESH_FORMATS)}, got {str(path)!r}"
        )
    return MESH_FORMATS[suffix]


def mesh_bytes(mesh: Mesh, file_type: str) -> bytes:
    """Encode a mesh as GLB, OBJ, STL or PLY bytes."""
    tm = mesh.to_trimesh()
    data = tm.export(file_type=file_type, include_normals=True) if file_type == "obj" \
        else tm.export(file_type=file_type)
    return data.encode() if isinstance(data, str) else data


def export_mesh(mesh: Mesh, path, *, animations=None) -> Path:
    """Write ``mesh`` to ``path``; the format follows the suffix (.glb, .obj, .stl, .ply).

    A rigged mesh (``mesh(..., rig=True)``) is written as a skinned GLB with its
    skeleton and, by default, a looping ``walk`` animation; only GLB can hold a rig.
    The file is written atomically. Returns the path.

    Parameters
    ----------
    mesh : Mesh
    path : str or Path
    animations : sequence of Clip, optional
        For a rigged mesh: the animations to write (default: ``[walk(mesh.skeleton)]``,
        see :func:`humevo.walk.walk` for gait values; ``[]`` for none).
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"mesh must be a humevo Mesh, got {type(mesh).__name__}")
    file_type = mesh_format(path)
    if mesh.rigged:
        if file_type != "glb":
            raise ValueError(
                f"path must end in .glb for a rigged mesh (OBJ, STL and PLY cannot hold a "
                f"skeleton), got {str(path)!r}"
            )
        from .gltf_skin import skinned_glb
        from .walk import Clip, walk

        clips = [walk(mesh.skeleton)] if animations is None else list(animations)
        for c in clips:
            if not isinstance(c, Clip):
                raise TypeError(f"animations must hold humevo Clips, got {type(c).__name__}")
        data = skinned_glb(mesh, clips)
    elif animations is not None:
        raise ValueError("animations need a rigged mesh (mesh(..., rig=True))")
    else:
        data = mesh_bytes(mesh, file_type)
    write_bytes_atomic(path, data)
    return Path(path)


def genome_to_json(genome) -> str:
    """JSON text of one genome: an object mapping the 96 gene names to alleles."""
    arr = as_genome(genome)
    return json.dumps(dict(zip(GENE_NAMES, arr.tolist(), strict=True)), indent=1)


def genome_from_json(text, *, source: str = "genome") -> np.ndarray:
    """Parse a genome: a list of 96 numbers, or an object of gene names (others stay 0.5).

    Every gene value must be a JSON number in [0, 1]; strings (``"0.8"``) and booleans are
    refused whether the genome is a list or an object. Errors are one-line
    ``ValueError``/``TypeError`` messages that start with ``source`` and quote at most
    about 60 characters of the input.

    Parameters
    ----------
    text : str or bytes
        The JSON text (at most `humevo.limits.MAX_GENOME_BYTES`).
    source : str
        What to call the input in messages (the file name).
    """
    if len(text) > limits.MAX_GENOME_BYTES:
        raise ValueError(
            f"{source} is longer than the {limits.MAX_GENOME_BYTES} bytes humevo reads "
            "for a genome (humevo.limits.MAX_GENOME_BYTES)"
        )
    return _genome_from_data(jsonio.parse_json(text, source=source), source)


def _genome_from_data(data, source: str) -> np.ndarray:
    if isinstance(data, dict):
        try:
            return genome_from_mapping(data)
        except (ValueError, TypeError) as exc:
            raise type(exc)(f"{source}: {exc}") from None
    if isinstance(data, list):
        if len(data) != len(GENE_NAMES):
            raise ValueError(f"{source}: a genome list must hold 96 numbers, got {len(data)}")
        values = [jsonio.real_value(v, f"{source}: gene {i} ({GENE_NAMES[i]})")
                  for i, v in enumerate(data)]
        return as_genome(np.array(values, dtype=float), name=f"{source}: genome")
    raise ValueError(
        f"{source} must hold a list of 96 numbers or an object of gene names, "
        f"got {quote(data)}"
    )


def save_genome(genome, path) -> Path:
    """Write one genome as JSON (atomically)."""
    write_bytes_atomic(path, genome_to_json(genome).encode())
    return Path(path)


def load_genome(path) -> np.ndarray:
    """Read a genome JSON file written by :func:`save_genome` or by hand.

    The file may hold at most `humevo.limits.MAX_GENOME_BYTES`; see `genome_from_json`
    for what it may contain. Messages name the file.
    """
    raw = jsonio.read_limited(path, max_bytes=limits.MAX_GENOME_BYTES, what="genome file")
    return genome_from_json(raw, source=f"genome file {os.fspath(path)}")
