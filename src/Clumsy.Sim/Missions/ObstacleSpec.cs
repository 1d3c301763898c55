namespace Clumsy.Sim.Missions;

/// <summary>An obstacle and the mission time span it is in the world.</summary>
/// <param name="Obstacle">The obstacle.</param>
/// <param name="AppearAtMs">When it appears, ms from the mission start (0: from the start).</param>
/// <param name="DisappearAtMs">When it is taken away, ms from the mission start, or null to stay.</param>
internal sealed record ObstacleSpec(Obstacle Obstacle, double AppearAtMs, double? DisappearAtMs);
