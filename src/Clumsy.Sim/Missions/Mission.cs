namespace Clumsy.Sim.Missions;

/// <summary>
/// A parsed and checked mission: the simulated world (vehicle, start pose, obstacles with their
/// appear and disappear times) and the rows of actions to run on <c>SimpleAgvInterface.Queue</c>.
/// </summary>
/// <param name="Source">The file it came from (a path, or the embedded default mission's name).</param>
/// <param name="Name">The mission's name.</param>
/// <param name="Description">What the mission shows, or null.</param>
/// <param name="Vehicle">The simulated vehicle's options, start pose included.</param>
/// <param name="Obstacles">The obstacles and when they are in the world.</param>
/// <param name="TimeLimitMs">Mission time after which the queue is stopped, ms.</param>
/// <param name="Rows">The rows, in order; never empty.</param>
internal sealed record Mission(
    string Source,
    string Name,
    string? Description,
    SimulatedVehicleOptions Vehicle,
    IReadOnlyList<ObstacleSpec> Obstacles,
    double TimeLimitMs,
    IReadOnlyList<RowSpec> Rows)
{
    /// <summary>Every action of every row, with its row.</summary>
    public IEnumerable<(RowSpec Row, ActionSpec Action)> AllActions =>
        Rows.SelectMany(r => r.Actions.Select(a => (r, a)));
}
