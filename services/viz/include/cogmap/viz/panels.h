#pragma once
// The viewer's panels, drawn straight from the topics' arrays (shapes from the messages
// themselves, as idl/cogmap.idl promises an outside tool can). A malformed sample gives a grey
// panel that says so, never a crash.
#include <cogmap.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace cogmap::viz {

// Heat maps (plot::HeatMap) are sent at native resolution (a few hundred bytes of PNG, next to
// nothing to encode) and scaled up by the page with image-rendering: pixelated.
// A grey panel with a message (no data yet, malformed sample).
cv::Mat Placeholder(int width, int height, const std::string& text);

// The left image, grey.
cv::Mat CameraPanel(const msg::StereoFrame& f);
// Rows nu, columns theta (native); an extra top row marks the readout heading in white.
cv::Mat HdPanel(const msg::HdState& s);
cv::Mat GridSheetPanel(const msg::GridState& s);
// Every conjunctive slice (ty, tx) of the module, tiled by velocity cell (nuy rows, nux columns)
// on one colour scale; the slice holding the most activity is outlined.
cv::Mat GridConjunctivePanel(const msg::GridState& s);
// Velocity cell (nuy, nux) of the slice with the most activity, or (-1, -1) if malformed.
std::pair<int, int> PeakVelocitySlice(const msg::GridState& s);

// The k most active granule cells (id, rate), highest rate first; ties by id.
std::vector<std::pair<std::uint32_t, float>> TopUnits(const msg::PlaceCode& c, int k);
// The place code on its sheet (PlaceSheet of n_cells: 80 x 80 for 6400) with the top units
// circled.
cv::Mat PlacePanel(const msg::PlaceCode& c, int top_k);
// Vertices, links (loop closures in red), loop events and the current pose; drawn with
// libs/plot.
cv::Mat MapPanel(const msg::MapUpdate& m);

// The BVC population of a stored code as the boundary map it encodes: a polar plot around the
// agent (centre), allocentric east to the right and north up, one ring per preferred distance
// (nearest inside, equal ring widths), each cell coloured by its rate (jet, own maximum).
cv::Mat BvcPanel(const msg::BvcActivation& a);

std::vector<unsigned char> EncodePng(const cv::Mat& img);
// The camera: a tenth of PNG's encoding time for a natural image.
std::vector<unsigned char> EncodeJpeg(const cv::Mat& img);

}  // namespace cogmap::viz
