//! Rooms from other formats as placer-scene/1 scenes (`docs/import.md`).
