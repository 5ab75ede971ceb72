#pragma once
/// Renders a Document: PDF (A4, vector plots, page numbers; QPdfWriter) and self-contained HTML
/// (inline CSS and inline SVG plots from QSvgGenerator; no external references). Both need a
/// QGuiApplication; ensureGuiApplication() starts one on the offscreen platform if none runs.

#include <string>

#include "reports/document.h"

namespace tvac::reports {

/// Starts a QGuiApplication on the offscreen platform unless one exists already (the GUI's).
void ensureGuiApplication();

/// Writes the PDF; returns the number of pages. Throws InputError naming the path.
int writePdf(const Document& document, const std::string& path);

/// The whole HTML page.
std::string toHtml(const Document& document);

}  // namespace tvac::reports
