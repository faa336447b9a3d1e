// Copyright 2026 mvbayes_ros maintainers
// SPDX-License-Identifier: MIT
//
// Batch driver for the 4D Association peer (Zhang et al., CVPR 2020), built against the
// peer's own sources by scripts/peer/build_4d_association.sh. It reads one scene in the Shelf
// detection layout (calibration.json, detections/<camera>.txt), runs the peer's associater and
// skeleton fitting frame by frame with the settings of the peer's own Shelf evaluation, and
// writes the 3D skeletons (SKEL19, the peer's serialisation) and the per-frame time.
//
//   four_d_association_driver LAYOUT_DIR OUT_SKELS [shelf|demo] [MODEL_DIR]
//
// shelf (default): the settings of the peer's Shelf evaluation (evaluate_shelf/main.cpp, its
// SKEL19_old model); demo: those of its own demo on its multi-person dataset (src/main.cpp,
// the SKEL19 model), tuned for tracking people who come and go.
// OUT_SKELS: "19 <frames>", then per frame the number of people, and per person its id and a
// 4 x 19 block (x, y, z in metres, and the joint's confidence). OUT_SKELS.timing: one line per
// frame, milliseconds of association plus fitting.
#include <chrono>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "kruskal_associater.h"
#include "skel_driver.h"
#include "skel_updater.h"

#ifndef PEER_SKEL_DIR
#define PEER_SKEL_DIR "data/skel"
#endif

int main(int argc, char** argv)
{
	if (argc < 3) {
		std::cerr << "usage: " << argv[0] << " LAYOUT_DIR OUT_SKELS [shelf|demo] [MODEL_DIR]"
			<< std::endl;
		return 2;
	}
	const std::string layout = argv[1];
	const std::string outPath = argv[2];
	const std::string settings = argc > 3 ? argv[3] : "shelf";
	if (settings != "shelf" && settings != "demo") {
		std::cerr << "unknown settings " << settings << " (shelf or demo)" << std::endl;
		return 2;
	}
	const bool demo = settings == "demo";
	const std::string modelDir = argc > 4 ? argv[4]
		: std::string(PEER_SKEL_DIR) + (demo ? "/SKEL19" : "/SKEL19_old");

	std::map<std::string, Camera> cams = ParseCameras(layout + "/calibration.json");
	Eigen::Matrix3Xf projs(3, cams.size() * 4);
	std::vector<std::vector<OpenposeDetection>> seqDetections(cams.size());
	int view = 0;
	for (auto iter = cams.begin(); iter != cams.end(); ++iter, ++view) {
		projs.middleCols(4 * view, 4) = iter->second.eiProj;
		seqDetections[view] = ParseDetections(layout + "/detections/" + iter->first + ".txt");
		// The layout normalises pixels by (width - 1, height - 1); the image size is the
		// calibration's (the peer's own demo takes it from the video instead).
		const cv::Size size = iter->second.imgSize;
		for (auto&& detection : seqDetections[view])
			for (auto&& joints : detection.joints) {
				joints.row(0) *= float(size.width - 1);
				joints.row(1) *= float(size.height - 1);
			}
	}
	size_t frames = seqDetections.front().size();
	for (const auto& seq : seqDetections)
		frames = std::min(frames, seq.size());

	KruskalAssociater associater(SKEL19, cams);
	SkelFittingUpdater updater(SKEL19, modelDir);
	if (demo) {   // src/main.cpp
		associater.SetMaxTempDist(0.3f);
		associater.SetMaxEpiDist(0.15f);
		associater.SetEpiWeight(1.f);
		associater.SetTempWeight(2.f);
		associater.SetViewWeight(1.f);
		associater.SetPafWeight(2.f);
		associater.SetHierWeight(1.f);
		associater.SetViewCntWelsh(1.0);
		associater.SetMinCheckCnt(10);
		associater.SetNodeMultiplex(true);
		associater.SetNormalizeEdge(true);
		// The demo scales these by its display rate: 512 px over the image width.
		const float rate = 512.f / float(cams.begin()->second.imgSize.width);
		updater.SetTemporalTransTerm(1e-1f / (rate * rate));
		updater.SetTemporalPoseTerm(1e-1f / (rate * rate));
	}
	else {   // evaluate_shelf/main.cpp
		associater.SetMaxTempDist(0.2f);
		associater.SetMaxEpiDist(0.15f);
		associater.SetEpiWeight(2.f);
		associater.SetTempWeight(2.f);
		associater.SetViewWeight(2.f);
		associater.SetPafWeight(1.f);
		associater.SetHierWeight(.5f);
		associater.SetViewCntWelsh(1.5f);
		associater.SetMinCheckCnt(1);
		associater.SetNodeMultiplex(true);
		associater.SetNormalizeEdge(true);
		updater.SetTriangulateThresh(0.05f);
		updater.SetMinTrackCnt(5);
		updater.SetBoneCapacity(100);
		updater.SetSquareShapeTerm(1e-2f);
		updater.SetRegularPoseTerm(1e-3f);
		updater.SetTemporalTransTerm(1e-1f);
		updater.SetTemporalPoseTerm(1e-2f);
		updater.SetShapeMaxIter(5);
		updater.SetPoseMaxIter(20);
		updater.SetInitActive(0.9f);
		updater.SetActiveRate(0.1f);
	}

	std::vector<std::map<int, Eigen::Matrix4Xf>> skels;
	std::ofstream timing(outPath + ".timing");
	for (size_t frame = 0; frame < frames; frame++) {
		const auto start = std::chrono::steady_clock::now();
		for (int v = 0; v < int(cams.size()); v++)
			associater.SetDetection(v, seqDetections[v][frame].Mapping(SKEL19));
		associater.SetSkels3dPrev(updater.GetSkel3d());
		associater.Associate();
		updater.Update(associater.GetSkels2d(), projs);
		const auto stop = std::chrono::steady_clock::now();
		timing << std::chrono::duration<double, std::milli>(stop - start).count() << "\n";
		skels.emplace_back(updater.GetSkel3d());
	}

	// The peer's SerializeSkels aborts on a sequence without any skeleton; write it ourselves.
	std::ofstream out(outPath);
	out << GetSkelDef(SKEL19).jointSize << "\t" << skels.size() << "\n";
	for (const auto& frameSkels : skels) {
		out << frameSkels.size() << "\n";
		for (const auto& skel : frameSkels)
			out << skel.first << "\n" << skel.second << "\n";
	}
	std::cout << "peer: " << frames << " frames, " << cams.size() << " cameras -> " << outPath
		<< std::endl;
	return 0;
}
