# Build the 4D Association peer's batch driver against the peer's own sources.
#   make -C scripts/peer PEER=/path/to/4d_association BUILD=/path/to/build -j2
# PEER: a checkout of github.com/zhangyux15/4d_association (branch windows, its src/).
# Needs libeigen3-dev, libopencv-dev, libjsoncpp-dev. The binary: $(BUILD)/four_d_association_driver.
PEER ?= $(error set PEER to the 4d_association checkout)
BUILD ?= $(PEER)/build-mvbayes
CXX ?= g++
CXXFLAGS ?= -O3 -march=native -fopenmp -std=c++17 -w
# The peer is written for MSVC; a few headers it relies on arriving transitively are forced in.
CPPFLAGS += -include cfloat -include climits -include fstream -include iostream -I$(PEER)/src $(shell pkg-config --cflags eigen3 opencv4 jsoncpp) \
	-DPEER_SKEL_DIR='"$(abspath $(PEER))/data/skel"'
LDLIBS += $(shell pkg-config --libs opencv4 jsoncpp) -fopenmp
PEER_SOURCES := $(filter-out $(PEER)/src/main.cpp,$(wildcard $(PEER)/src/*.cpp))
OBJECTS := $(patsubst $(PEER)/src/%.cpp,$(BUILD)/%.o,$(PEER_SOURCES)) $(BUILD)/driver.o

$(BUILD)/four_d_association_driver: $(OBJECTS)
	$(CXX) $(CXXFLAGS) -o $@ $^ $(LDLIBS)

$(BUILD)/%.o: $(PEER)/src/%.cpp | $(BUILD)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c -o $@ $<

$(BUILD)/driver.o: four_d_association_driver.cpp | $(BUILD)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c -o $@ $<

$(BUILD):
	mkdir -p $@
