using System.Collections;

namespace ClumsyCore;

/// <summary>
/// A movement or condition that carries the pilot it drives, so a DriveTask started with it runs on
/// that pilot (its clock, its watchdog, its drives zeroed on a stop). Made by
/// <see cref="PilotBase.Bind"/>; part of the pilot layer, so the pilot needs nothing of the movements.
/// </summary>
/// <param name="pilot">The pilot.</param>
/// <param name="inner">The iterator.</param>
internal sealed class BoundSequence(PilotBase pilot, IEnumerable<bool> inner) : IEnumerable<bool>, IDriveTaskBinding
{
    /// <inheritdoc/>
    public IDriveTaskListener Listener => pilot;

    /// <inheritdoc/>
    public IEnumerator<bool> GetEnumerator() => inner.GetEnumerator();

    IEnumerator IEnumerable.GetEnumerator() => GetEnumerator();
}
