//! Figures from traces (SVG and PNG, bundled font, no system font libraries).
