namespace Clumsy.Sim.Missions;

/// <summary>What the header record of <c>run.jsonl</c> says beyond the format, the version and the fields.</summary>
/// <param name="Mission">The mission's name.</param>
/// <param name="MissionFile">The file it came from (a path, or the embedded default mission's name).</param>
/// <param name="Seed">The vehicle's seed.</param>
/// <param name="VirtualTime">Whether the clock is virtual.</param>
/// <param name="StartUtc">When the run started, wall-clock UTC.</param>
/// <param name="TimeLimitMs">The mission's time limit, ms.</param>
/// <param name="Rows">How many rows the mission has.</param>
internal sealed record RunLogHeader(string Mission, string MissionFile, int Seed, bool VirtualTime, DateTimeOffset StartUtc, double TimeLimitMs, int Rows);
