using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>One DriveTask's statistics.</summary>
/// <param name="Name">The task's name (<c>row.action.phase</c>).</param>
/// <param name="Statistics">Its statistics.</param>
public sealed record TaskTicks(string Name, DriveTaskStatistics Statistics);
