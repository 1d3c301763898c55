namespace Clumsy.Sim.Missions;

/// <summary><c>timeout</c>: <see cref="TimeoutCheck"/>.</summary>
internal sealed record TimeoutCondition(int Index, bool Fail, double Ms) : ConditionSpec(Index, Fail)
{
    /// <inheritdoc/>
    public override string Type => "timeout";
}
