namespace Clumsy.Sim.Missions;

/// <summary>
/// <c>obstacle</c>: <c>ObstacleCloseCheck</c> with a fixed <paramref name="DistThres"/>; without one, a
/// <c>ProtectiveFieldCheck</c> whose threshold grows with speed (<paramref name="Margin"/>,
/// <paramref name="Deceleration"/>: its parameters, else its defaults and the vehicle's braking limit).
/// <paramref name="Implicit"/>: not in the file, added by the loader to a line or path action that names
/// no obstacle condition, so that no built-in movement drives blind; it fails the action.
/// </summary>
internal sealed record ObstacleCondition(
    int Index,
    bool Fail,
    double? DistThres,
    double? StaleAfter,
    double? Margin = null,
    double? Deceleration = null,
    bool Implicit = false) : ConditionSpec(Index, Fail)
{
    /// <inheritdoc/>
    public override string Type => "obstacle";
}
