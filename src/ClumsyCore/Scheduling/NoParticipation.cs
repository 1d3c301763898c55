namespace ClumsyCore;

/// <summary>A participation that does nothing.</summary>
internal sealed class NoParticipation : IDisposable
{
    /// <summary>The single instance.</summary>
    public static readonly NoParticipation Instance = new();

    /// <inheritdoc/>
    public void Dispose()
    {
    }
}
