namespace ClumsyCore;

/// <summary>A movement or condition sequence that carries the vehicle it belongs to.</summary>
internal interface IDriveTaskBinding
{
    /// <summary>The listener (pilot) the sequence drives, or null.</summary>
    IDriveTaskListener? Listener { get; }
}
