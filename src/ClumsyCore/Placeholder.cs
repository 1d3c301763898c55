namespace ClumsyCore;
