namespace Clumsy.Vda5050;

/// <summary>A JSON object with no members.</summary>
/// <remarks><b>Threads.</b> Immutable; any thread.</remarks>
public sealed class EmptyObject
{
}
