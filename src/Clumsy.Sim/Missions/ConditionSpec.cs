namespace Clumsy.Sim.Missions;

/// <summary>A stop condition attached to a movement.</summary>
/// <param name="Index">Its position in <c>until</c>, 0-based; its DoUntil id is <c>Index + 1</c>.</param>
/// <param name="Fail">Whether the action fails (the rest of the row is skipped) when it fires, instead of ending.</param>
internal abstract record ConditionSpec(int Index, bool Fail)
{
    /// <summary>The condition's type as written in the file.</summary>
    public abstract string Type { get; }

    /// <summary>The id <c>DoUntil</c> gives it, and <c>stopped_reason</c> reports when it fires.</summary>
    public int Id => Index + 1;
}
