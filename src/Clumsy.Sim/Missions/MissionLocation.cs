namespace Clumsy.Sim.Missions;

/// <summary>Where in a mission file something is: the row, the action, the field, or a line and position.</summary>
/// <param name="RowIndex">The row, or null.</param>
/// <param name="RowName">The row's name, or null.</param>
/// <param name="ActionIndex">The action within the row, or null.</param>
/// <param name="ActionType">The action's type, or null.</param>
/// <param name="Field">The field's path, or null.</param>
/// <param name="Line">1-based line of malformed JSON, or null.</param>
/// <param name="Position">1-based byte position in the line, or null.</param>
internal readonly record struct MissionLocation(
    int? RowIndex = null,
    string? RowName = null,
    int? ActionIndex = null,
    string? ActionType = null,
    string? Field = null,
    long? Line = null,
    long? Position = null)
{
    /// <summary>The whole file.</summary>
    public static MissionLocation File => default;

    /// <summary>The same place, one field deeper.</summary>
    /// <param name="name">The field's name (or an <c>[i]</c> index).</param>
    /// <returns>The field's location.</returns>
    public MissionLocation Child(string name) => this with
    {
        Field = Field is null ? name : name.StartsWith('[') ? Field + name : $"{Field}.{name}",
    };

    /// <summary>The same place with the field replaced.</summary>
    /// <param name="field">The field's path.</param>
    /// <returns>The location.</returns>
    public MissionLocation WithField(string? field) => this with { Field = field };
}
