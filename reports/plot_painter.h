#pragma once
/// Draws the report's plots with QPainter, so one drawing serves the PDF (QPdfWriter, vector)
/// and the HTML (QSvgGenerator, inline SVG). Sizes are given in "points" of 1/96 inch times
/// `unit` (device pixels per such point), so a plot looks the same on either device.

#include <QPainter>
#include <QRectF>

#include "reports/document.h"

namespace tvac::reports {

void paintTimePlot(QPainter& p, const QRectF& area, const TimePlot& plot, double unit);
void paintScatter(QPainter& p, const QRectF& area, const ScatterPlot& plot, double unit);

/// The colour of a series, a pass/fail mark, an event style.
QColor colourOf(Colour c);
QColor markColour(Mark m);

/// Axis ticks at 1, 2, 2.5 or 5 times a power of ten, about `target` of them, covering [lo, hi].
std::vector<double> niceTicks(double lo, double hi, int target);

}  // namespace tvac::reports
