// Replays an ns-2 movement file with ns-3's Ns2MobilityHelper and prints every node's
// position at the times of a CSV (node,t,x,y,z): node,t,x,y,z as ns-3 has them.
#include "ns3/core-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"

#include <cstdio>
#include <fstream>
#include <sstream>

using namespace ns3;

static void
Report(uint32_t node, double t)
{
    Vector p = NodeList::GetNode(node)->GetObject<MobilityModel>()->GetPosition();
    std::printf("%u,%.17g,%.17g,%.17g,%.17g\n", node, t, p.x, p.y, p.z);
}

int
main(int argc, char* argv[])
{
    if (argc != 4)
    {
        std::fprintf(stderr, "usage: replay_trace TRACE.ns2 POSITIONS.csv NODES\n");
        return 2;
    }
    NodeContainer nodes;
    nodes.Create(std::stoul(argv[3]));
    Ns2MobilityHelper trace(argv[1]);
    trace.Install();
    std::ifstream in(argv[2]);
    std::string line;
    std::getline(in, line);
    std::printf("node,t,x,y,z\n");
    while (std::getline(in, line))
    {
        std::stringstream fields(line);
        std::string node, t;
        std::getline(fields, node, ',');
        std::getline(fields, t, ',');
        Simulator::Schedule(Seconds(std::stod(t)), &Report, std::stoul(node), std::stod(t));
    }
    Simulator::Run();
    Simulator::Destroy();
    return 0;
}
