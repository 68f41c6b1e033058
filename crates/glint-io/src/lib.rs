//! glint-io: scene readers (pbrt-v4, PLY) and image readers/writers.
